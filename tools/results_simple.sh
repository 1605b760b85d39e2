#!/usr/bin/env bash
# The M10 §IV-A experiment: both tactile layouts × SEEDS, DURATION s each, JOBS at a time,
# into OUT/<layout>-seed<N>/, then `fetalsim analyze` of each (direction window: the last tenth).
# usage: tools/results_simple.sh OUT [DURATION=10000] [SEEDS="1 2 3 4 5"] [JOBS=2]
# Runs are taken seed by seed, both layouts of a seed together. A run folder that already holds
# an interrupted run is resumed, and a finished shorter run is extended to DURATION (both exact:
# the result is that of one uninterrupted run). FETALSIM_BIN selects the binary (default
# build/fetalsim); give long batches a copy, so that a rebuild does not change them midway.
# SCENARIO_SUFFIX picks a variant: SCENARIO_SUFFIX=_m10 runs scenarios/simple_<layout>_m10.toml.
set -euo pipefail
OUT="$1"; DURATION="${2:-10000}"; SEEDS="${3:-1 2 3 4 5}"; JOBS="${4:-2}"
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BIN="${FETALSIM_BIN:-$ROOT/build/fetalsim}"
mkdir -p "$OUT"
run_one() {
  local layout="$1" seed="$2" dir="$OUT/$1-seed$2"
  if [ -d "$dir/checkpoints" ]; then
    local t_end last
    t_end=$(grep -E '^t = ' "$dir/status.toml" | tail -1 | sed 's/t = //')
    last=$(grep -E '^status = ' "$dir/status.toml" | tail -1)
    if [ "$last" = 'status = "complete"' ] && /usr/bin/python3 -c "import sys; sys.exit(0 if float('$t_end') >= $DURATION else 1)"; then
      return 0
    fi
    # continue an interrupted run, or extend a finished shorter one
    "$BIN" resume "$dir" --duration "$DURATION" --quiet >> "$dir.log" 2>&1
  else
    "$BIN" run "$ROOT/scenarios/simple_$layout${SCENARIO_SUFFIX:-}.toml" --out "$dir" --seed "$seed" --duration "$DURATION" \
      --quiet --set output.circuit_params.rate=0.1 > "$dir.log" 2>&1
  fi
}
export -f run_one; export OUT DURATION BIN ROOT SCENARIO_SUFFIX
for s in $SEEDS; do for layout in uniform uneven; do echo "$layout $s"; done; done | xargs -P "$JOBS" -L 1 bash -c 'run_one $0 $1'
from=$(/usr/bin/python3 -c "print($DURATION * 0.9)")   # the last tenth: 9,000-10,000 s for M10's 10,000 s
for d in "$OUT"/*-seed*/; do "$BIN" analyze "$d" --from "$from" --to "$DURATION" > /dev/null; done
echo "done: $OUT"
