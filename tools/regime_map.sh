#!/usr/bin/env bash
# Regime map of the one-joint model (MODEL.md §5.2, issue "is the model alive?"): runs
# I_tonic ∈ {0.4, ..., 1.0} × both tendon-organ readings for DURATION seconds each, JOBS at a
# time (GNU parallel if installed, else xargs -P), into OUT/itonic<I>_<units>/. Then
#   /usr/bin/python3 tools/regime_map.py OUT
# computes the activity measures and draws OUT/regime_map.png.
# usage: tools/regime_map.sh OUT [DURATION=300] [JOBS=2] [SCENARIO=scenarios/simple_uniform.toml]
set -euo pipefail
OUT="$1"; DURATION="${2:-300}"; JOBS="${3:-2}"; SCEN="${4:-scenarios/simple_uniform.toml}"
BIN="$(dirname "$0")/../build/fetalsim"
mkdir -p "$OUT"
jobs_list() {
  for units in nA normalised; do
    for it in 0.4 0.5 0.6 0.7 0.8 0.9 1.0; do
      echo "$it $units"
    done
  done
}
run_one() {
  local it="$1" units="$2" dir="$OUT/itonic${1}_$2"
  [ -f "$dir/status.toml" ] && grep -q complete "$dir/status.toml" && return 0
  rm -rf "$dir"
  "$BIN" run "$SCEN" --out "$dir" --duration "$DURATION" --quiet \
    --set neuro.i_tonic="$it" --set neuro.tendon_organ_units="$units" \
    --set output.circuit.rate=20.0 --set output.muscles.rate=20.0 > "$dir.log" 2>&1
}
export -f run_one; export OUT DURATION SCEN BIN
jobs_list | xargs -P "$JOBS" -L 1 bash -c 'run_one $0 $1'
echo "regime map runs done in $OUT"
