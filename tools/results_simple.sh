#!/usr/bin/env bash
# The M10 §IV-A experiment: both tactile layouts × SEEDS, DURATION s each, JOBS at a time,
# into OUT/<layout>-seed<N>/, then `fetalsim analyze` of each (direction window: the last half).
# usage: tools/results_simple.sh OUT [DURATION=10000] [SEEDS="1 2 3 4 5"] [JOBS=2]
set -euo pipefail
OUT="$1"; DURATION="${2:-10000}"; SEEDS="${3:-1 2 3 4 5}"; JOBS="${4:-2}"
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BIN="$ROOT/build/fetalsim"
mkdir -p "$OUT"
run_one() {
  local layout="$1" seed="$2" dir="$OUT/$1-seed$2"
  if [ -f "$dir/status.toml" ] && grep -q complete "$dir/status.toml"; then return 0; fi
  if [ -d "$dir/checkpoints" ]; then
    "$BIN" resume "$dir" --quiet > "$dir.log" 2>&1     # continue an interrupted run
  else
    "$BIN" run "$ROOT/scenarios/simple_$layout.toml" --out "$dir" --seed "$seed" --duration "$DURATION" \
      --quiet --set output.circuit_params.rate=0.1 > "$dir.log" 2>&1
  fi
}
export -f run_one; export OUT DURATION BIN ROOT
for layout in uniform uneven; do for s in $SEEDS; do echo "$layout $s"; done; done | xargs -P "$JOBS" -L 1 bash -c 'run_one $0 $1'
half=$(/usr/bin/python3 -c "print($DURATION / 2)")
for d in "$OUT"/*-seed*/; do "$BIN" analyze "$d" --from "$half" --to "$DURATION" > /dev/null; done
echo "done: $OUT"
