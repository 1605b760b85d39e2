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
"$FETALSIM" run "$SCEN" --out "$tmp/full" --duration 6 --set output.checkpoint_interval=1.0 --quiet > /dev/null

set +e
"$FETALSIM" run "$SCEN" --out "$tmp/cut" --duration 6 --set output.checkpoint_interval=1.0 --quiet \
  --abort-after-checkpoint 2 > /dev/null 2>&1
rc=$?
set -e
[ "$rc" -eq 137 ] || { echo "FAIL: the aborted run exited $rc, not 137"; exit 1; }
# The file is readable and holds what was flushed at checkpoint 2 (t = 2 s: 201 samples).
rows=$(h5dump -H -d /q/time "$tmp/cut/results.h5" | grep -o 'DATASPACE  SIMPLE { ( [0-9]*' | grep -o '[0-9]*$')
[ "$rows" = "201" ] || { echo "FAIL: interrupted file has $rows rows of q, expected 201"; exit 1; }
"$FETALSIM" resume "$tmp/cut" --quiet > /dev/null
"${H5COMPARE[@]}" "$tmp/full/results.h5" "$tmp/cut/results.h5"
echo "abrupt exit after checkpoint 2, resumed: equal to the uninterrupted run"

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
