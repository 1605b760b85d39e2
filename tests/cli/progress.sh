#!/usr/bin/env bash
# The progress line and the summary give one speed for one run (issue 22, item 5): the last
# progress line (stderr, a plain log line when stderr is not a terminal) is printed after the
# last flush and checkpoint, with the summary's wall time, for a run and for a resumed one.
set -eu
FETALSIM="$1"; SCEN="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
check() {  # check OUT ERR
  local p s
  p=$(grep -o '| [0-9.e+-]* simulated s per wall s' "$2" | tail -n1 | grep -o '[0-9.e+-]*' | head -n1)
  s=$(sed -n 's/^speed: \([0-9.e+-]*\) simulated s per wall s.*/\1/p' "$1")
  [ -n "$p" ] && [ "$p" = "$s" ] || { echo "FAIL: progress $p, summary $s simulated s per wall s"; cat "$1" "$2"; exit 1; }
  echo "  one speed: $s simulated s per wall s"
}
"$FETALSIM" run "$SCEN" --out "$tmp/run" --duration 2 --set output.checkpoint_interval=1 > "$tmp/out.txt" 2> "$tmp/err.txt"
check "$tmp/out.txt" "$tmp/err.txt"
"$FETALSIM" resume "$tmp/run" --duration 3 > "$tmp/out2.txt" 2> "$tmp/err2.txt"
check "$tmp/out2.txt" "$tmp/err2.txt"
echo "progress and summary agree on the speed"
