#!/usr/bin/env bash
# The effect of the one-joint model's skin refinement on its mechanics (24 x 6 x 4 facets ->
# 48 x 6 x 6, so that every tactile point has a face of its own; docs/choices.md): 1 s runs at
# rtol 1e-10 without touch (no tactile points: the wall and the fluid act on the skin, the
# sensors are gone, so the two skins can be compared), on the old and the new skin, and the
# solver's own scatter on the new skin (rtol 1e-10 against 1e-11). Prints the largest
# difference in the joint quaternion for each pair.
# usage: tools/skin_refinement.sh OUT
set -euo pipefail
OUT="$1"; LAYOUT=uniform  # the layout is irrelevant without its points
SRC="$(cd "$(dirname "$0")/.." && pwd)"
BIN="${FETALSIM_BIN:-$SRC/build/fetalsim}"
mkdir -p "$OUT"
printf 'extends = "%s"\n[tactile]\npoints = []\n' "$SRC/models/simple/$LAYOUT.toml" > "$OUT/fine_skin.toml"
printf 'extends = "fine_skin.toml"\n[[skin]]\nsegment = "upper"\naround = 24\nalong = 6\nrings = 4\n' > "$OUT/coarse_skin.toml"
common=(--duration 1 --quiet --set solver.atol=1e-12
        --set output.checkpoint_interval=0 --set output.q.rate=1000)
run() { local dir="$1"; shift; [ -f "$OUT/$dir/results.h5" ] || "$BIN" run "$SRC/scenarios/simple_$LAYOUT.toml" --out "$OUT/$dir" "${common[@]}" "$@" > /dev/null; }
run coarse_1e-10 --set model.file="$OUT/coarse_skin.toml" --set solver.rtol=1e-10
run fine_1e-10 --set model.file="$OUT/fine_skin.toml" --set solver.rtol=1e-10
run fine_1e-11 --set model.file="$OUT/fine_skin.toml" --set solver.rtol=1e-11
/usr/bin/python3 - "$OUT" <<'PY'
import sys, h5py, numpy as np
out = sys.argv[1]
def q(run):
    with h5py.File(f"{out}/{run}/results.h5", "r") as f:
        return f["q/data"][:]
def diff(a, b):
    A, B = q(a), q(b)
    return np.abs(A - B).max(), np.abs(A[-1] - B[-1]).max()
for a, b, what in [("coarse_1e-10", "fine_1e-10", "skin 24x6x4 vs 48x6x6, rtol 1e-10"),
                   ("fine_1e-10", "fine_1e-11", "solver scatter: rtol 1e-10 vs 1e-11, skin 48x6x6")]:
    m, e = diff(a, b)
    print(f"{what}: max |dq| over 1 s {m:.3g}, at 1 s {e:.3g}")
PY
