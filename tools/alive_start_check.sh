#!/usr/bin/env bash
# How the alive fetus's start at rest holds at a given I_tonic (docs/results/fetal_regime_map.md,
# "The start at higher I_tonic"): 0.1 s without touch or learning, for each configuration,
# and the largest joint speed |u| (rad/s) and the largest deviation of any muscle's activation
# from its start at 5, 10, 20, 50 and 100 ms.
# usage: tools/alive_start_check.sh OUT [CONFIG...]
#   each CONFIG is a quoted list of --set values, e.g. "neuro.i_tonic=1.0 muscles.fmax_scale=0.1"
set -euo pipefail
OUT="$1"; shift
SRC="$(cd "$(dirname "$0")/.." && pwd)"
BIN="${FETALSIM_BIN:-$SRC/build/fetalsim}"
[ $# -gt 0 ] || set -- "neuro.i_tonic=0.6" "neuro.i_tonic=0.8" "neuro.i_tonic=1.0" "neuro.i_tonic=1.2" \
  "neuro.i_tonic=1.0 neuro.osc_jitter=0" "neuro.i_tonic=1.0 muscles.fmax_scale=0.1" \
  "neuro.i_tonic=1.0 muscles.fmax_scale=1e-6"
mkdir -p "$OUT"
i=0
for cfg in "$@"; do
  i=$((i + 1))
  sets=()
  for kv in $cfg; do sets+=(--set "$kv"); done
  dir="$OUT/run$i"
  rm -rf "$dir"
  "$BIN" run "$SRC/scenarios/fetus_alive_tpd.toml" --out "$dir" --duration 0.1 --quiet \
    --set learning.enabled=false --set neuro.g_alpha=0 --set neuro.g_no=0 \
    --set output.u.rate=1000 --set output.muscles.rate=1000 "${sets[@]}" > "$dir.log" 2>&1
  echo "$cfg" > "$dir.config"
done
/usr/bin/python3 - "$OUT" "$i" <<'PY'
import sys, h5py, numpy as np
out, n = sys.argv[1], int(sys.argv[2])
ms = [5, 10, 20, 50, 100]
print("| configuration | " + " | ".join(f"|u| at {t} ms" for t in ms) + " | activation change at 100 ms |")
print("|---|" + "---|" * (len(ms) + 1))
for i in range(1, n + 1):
    cfg = open(f"{out}/run{i}.config").read().strip()
    f = h5py.File(f"{out}/run{i}/results.h5", "r")
    u, t = f["u/data"][()], f["u/time"][()]
    cols = [c.decode() if isinstance(c, bytes) else c for c in f["muscles"].attrs["columns"]]
    act = f["muscles/data"][()][:, [k for k, c in enumerate(cols) if c.endswith(".activation")]]
    row = [np.abs(u[np.argmin(np.abs(t - m * 1e-3))]).max() for m in ms]
    print(f"| {cfg} | " + " | ".join(f"{v:.2g}" for v in row) + f" | {np.abs(act[-1] - act[0]).max():.2g} |")
PY
