#!/usr/bin/env bash
# The physics skin's convergence study (docs/fetal_body.md, "The physics skin"): the TPD fetus's
# 1.5 s kick-and-reach script (scenarios/fetus_tpd.toml) with the physics skin at today's
# 54,432 faces (the reference: models/fetus/body.toml's skins, the physics skin the skin
# itself) and at three coarser resolutions (models/fetus/skin_resolution/r2, r3, r4.toml), plus
# the solver's own scatter at the reference resolution (rtol 1e-6 against 1e-8). The tactile
# points are the same in every run (the skin itself carries them). For each run against the
# reference: the end sites' largest distance over the run (the hands' and feet's end points),
# the wall and self-contact forces and contact areas (RMS difference over the run, relative to
# the reference's RMS), the segments' wall and self-contact forces (the same, over all
# segments), hand-face contact time, the steps and the run's CPU time.
# usage: tools/skin_resolution.sh OUT [DURATION]   (FETALSIM_BIN: the binary, default build/fetalsim)
set -euo pipefail
OUT="$1"; DUR="${2:-1.5}"
SRC="$(cd "$(dirname "$0")/.." && pwd)"
BIN="${FETALSIM_BIN:-$SRC/build/fetalsim}"
mkdir -p "$OUT"
common=(--duration "$DUR" --quiet --set output.checkpoint_interval=0 --set output.sites.rate=1000
        --set output.contact.rate=1000 --set output.segment_forces.rate=100)
run() {
  local dir="$1"; shift
  [ -f "$OUT/$dir/done" ] && return
  rm -rf "$OUT/$dir"
  /usr/bin/time -f "%U %M" -o "$OUT/$dir.time" "$BIN" run "$SRC/scenarios/fetus_tpd.toml" --out "$OUT/$dir" "${common[@]}" "$@" > "$OUT/$dir.log"
  touch "$OUT/$dir/done"
}
run ref
run ref_rtol1e-8 --set solver.rtol=1e-8 --set solver.atol=1e-10
for r in r2 r3 r4; do run "$r" --set model.file="$SRC/models/fetus/skin_resolution/$r.toml"; done
/usr/bin/python3 "$SRC/tools/skin_resolution.py" "$OUT" ref ref_rtol1e-8 r2 r3 r4
