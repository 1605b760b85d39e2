#!/usr/bin/env bash
# A run stopped after a checkpoint and resumed gives the same datasets as one that never
# stopped: (1) an abrupt exit half an interval after checkpoint 2 (no flush, as a kill);
# (2) a real SIGKILL at whatever point the run has reached after its second checkpoint.
# Compared strictly (tests/tools/h5compare.py: names, shapes, dtypes, chunking, attributes,
# bytes): h5diff 1.10 would pass a resumed file that came out short.
set -eu
FETALSIM="$1"; SCEN="$2"
H5COMPARE=(/usr/bin/python3 "$(dirname "$0")/../tools/h5compare.py")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$FETALSIM" run "$SCEN" --out "$tmp/full" --duration 6 --set output.checkpoint_interval=1.0 --quiet > "$tmp/full.txt"

set +e
"$FETALSIM" run "$SCEN" --out "$tmp/cut" --duration 6 --set output.checkpoint_interval=1.0 --quiet \
  --abort-after-checkpoint 2 > /dev/null 2>&1
rc=$?
set -e
[ "$rc" -eq 137 ] || { echo "FAIL: the aborted run exited $rc, not 137"; exit 1; }
# The file is readable and holds what was flushed at checkpoint 2 (t = 2 s: 201 samples).
rows=$(h5dump -H -d /q/time "$tmp/cut/results.h5" | grep -o 'DATASPACE  SIMPLE { ( [0-9]*' | grep -o '[0-9]*$')
[ "$rows" = "201" ] || { echo "FAIL: interrupted file has $rows rows of q, expected 201"; exit 1; }
"$FETALSIM" resume "$tmp/cut" --quiet > "$tmp/resume.txt"
"${H5COMPARE[@]}" "$tmp/full/results.h5" "$tmp/cut/results.h5"
echo "abrupt exit after checkpoint 2, resumed: equal to the uninterrupted run"
# What resume prints (issue 22, item 3): the counters since t = 0 are the uninterrupted run's,
# and the speed's steps per simulated second are this resume's steps over its 4 s (t = 2 to 6).
total=$(sed -n 's/^solver: //p' "$tmp/full.txt")
since=$(sed -n 's/^solver (since t = 0): //p' "$tmp/resume.txt")
[ -n "$total" ] && [ "$since" = "$total" ] || { echo "FAIL: resume's counters since t = 0 '$since', the run's '$total'"; exit 1; }
span=$(sed -n 's/^solver (this resume, t = 2 to 6 s): \([0-9]*\) steps.*/\1/p' "$tmp/resume.txt")
rate=$(sed -n 's/^speed: .*s simulated), \([0-9.]*\) steps and.*/\1/p' "$tmp/resume.txt")
[ -n "$span" ] && [ -n "$rate" ] || { echo "FAIL: resume printed no span or rate"; cat "$tmp/resume.txt"; exit 1; }
all=$(echo "$total" | grep -o '^[0-9]*')
/usr/bin/python3 -c "import sys; s, r, a = int('$span'), float('$rate'), int('$all'); sys.exit(0 if 0 < s < a and abs(r - s / 4.0) <= 0.05 else 1)" ||
  { echo "FAIL: this resume's $span steps over 4 s against the printed $rate per s (of $all in all)"; exit 1; }
echo "resume prints the counters since t = 0 and this resume's ($span steps, $rate per simulated s)"

# A real kill: a longer run, SIGKILL once its second checkpoint exists.
"$FETALSIM" run "$SCEN" --out "$tmp/full2" --duration 40 --set output.checkpoint_interval=2.0 --quiet > /dev/null
"$FETALSIM" run "$SCEN" --out "$tmp/kill" --duration 40 --set output.checkpoint_interval=2.0 --quiet > /dev/null 2>&1 &
pid=$!
for _ in $(seq 1 600); do
  [ -e "$tmp/kill/checkpoints/checkpoint_00000002.bin" ] && break
  sleep 0.01
done
kill -9 "$pid" 2>/dev/null || true
wait "$pid" 2>/dev/null || true
if [ -e "$tmp/kill/status.toml" ]; then
  echo "note: the run finished before the kill; the resume below is of a complete run"
fi
"$FETALSIM" resume "$tmp/kill" --quiet > /dev/null
"${H5COMPARE[@]}" "$tmp/full2/results.h5" "$tmp/kill/results.h5"
echo "SIGKILL after checkpoint 2, resumed: equal to the uninterrupted run"
