#!/usr/bin/env bash
# Issue 18: does passive joint stiffness inside the ranges make the alive fetus's balanced
# start a stable rest? For each stiffness K (N·m/rad, the same at every joint between two
# segments, the rest at the initial posture: tools/joint_stiffness_variant.py) and each I_tonic,
# bench/posture_stability's count of growing modes and the fastest one; then the start itself
# (tools/alive_start_check.sh: the largest joint speed over the first 0.1 s) for the pairs given
# in STARTS. Prints markdown tables (docs/results/joint_stiffness.md).
# usage: bash tools/joint_stiffness_study.sh OUT ["K ..."] ["I_TONIC ..."] ["I_TONIC:K ..."]
#   defaults: K 0 1e-4 3e-4 1e-3 3e-3 1e-2 3e-2 1e-1; I_tonic 0.6 0.8 1.0 1.2; starts 0.6:0
#   0.6:1e-3 1.2:0 1.2:1e-1 (K 0 = the model without springs, alive_tpd_free_joints.toml)
set -euo pipefail
OUT="$1"
KS="${2:-0 1e-4 3e-4 1e-3 3e-3 1e-2 3e-2 1e-1}"
ITS="${3:-0.6 0.8 1.0 1.2}"
STARTS="${4:-0.6:0 0.6:1e-3 1.2:0 1.2:1e-1}"
SRC="$(cd "$(dirname "$0")/.." && pwd)"
BENCH="${BENCH:-$SRC/build/bench/posture_stability}"
SCEN="$SRC/scenarios/fetus_alive_tpd.toml"
# The variants add springs to the model without them (alive_tpd.toml has its own, 0.1).
BASE="$SRC/models/fetus/alive_tpd_free_joints.toml"
mkdir -p "$OUT"
model_for() {  # the model file for stiffness $1 (0: the model without springs)
  if [ "$1" = 0 ]; then echo "$BASE"; return; fi
  python3 "$SRC/tools/joint_stiffness_variant.py" "$BASE" "$OUT/joints_k$1.toml" --stiffness "$1" > /dev/null
  echo "$OUT/joints_k$1.toml"
}
echo "| I_tonic | k (N·m/rad) | growing modes | fastest: λ (1/s²) | e-folding (ms) | its largest component |"
echo "|---|---|---|---|---|---|"
for it in $ITS; do
  for k in $KS; do
    m=$(model_for "$k")
    sets=(--set "neuro.i_tonic=$it")
    [ -n "$m" ] && sets+=(--set "model.file=$m")
    out=$("$BENCH" "$SCEN" "${sets[@]}" 2>&1) || { echo "posture_stability failed: $out" >&2; exit 1; }
    echo "$out" > "$OUT/stability_it${it}_k$k.txt"
    n=$(echo "$out" | sed -n 's/.*: \([0-9]*\) eigenvalues with a positive real part.*/\1/p')
    top=$(echo "$out" | grep -A1 "e-folding (ms)" | tail -1)
    if [ "$n" = 0 ]; then
      echo "| $it | $k | 0 | | | |"
    else
      echo "$top" | awk -v it="$it" -v k="$k" -v n="$n" '{c = $5; sub(/,$/, "", c); printf "| %s | %s | %s | %s | %s | %s %s |\n", it, k, n, $1, $3, $4, c}'
    fi
  done
done
echo
cfgs=()
for p in $STARTS; do
  it="${p%%:*}"; k="${p##*:}"
  m=$(model_for "$k")
  c="neuro.i_tonic=$it"
  [ -n "$m" ] && c="$c model.file=$m"
  cfgs+=("$c")
done
bash "$SRC/tools/alive_start_check.sh" "$OUT/start" "${cfgs[@]}" | sed "s|$OUT/||g"
