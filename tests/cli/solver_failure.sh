#!/usr/bin/env bash
# A solver failure (dz/dt = 700·z overflows just after t = 1): exit code 1, a message naming
# the failure, status.toml recording it, results.h5 readable with everything computed, the
# checkpoints before the failure valid (resume restarts from t = 1 and meets the same failure).
# With the default Adams + fixed point the step size collapses (fetalsim's own check); with
# Newton iteration CVODE itself fails (CV_CONV_FAILURE), whose message once leaked CVODE's flag
# name (the sanitizer run, tools/test.sh --sanitize, fails on such a leak). Both messages name
# the state whose local error estimate is largest (the one state, dde:z).
set -u
FETALSIM="$1"; SCEN="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
args=(--set delay.a=700.0 --set delay.gain=0.0 --set output.checkpoint_interval=0.5 --duration 3 --quiet)
"$FETALSIM" run "$SCEN" --out "$tmp/r" "${args[@]}" > /dev/null 2> "$tmp/err"
rc=$?
[ "$rc" -eq 1 ] || { echo "FAIL: exit $rc, expected 1"; cat "$tmp/err"; exit 1; }
grep -q "solver failure at t = 1.00" "$tmp/err" || { echo "FAIL: message: $(cat "$tmp/err")"; exit 1; }
grep -q "largest weighted local error estimate of the last step tried is in dde:z (last accepted value" "$tmp/err" \
  || { echo "FAIL: the message does not name the state: $(cat "$tmp/err")"; exit 1; }
grep -q 'status = "solver failure"' "$tmp/r/status.toml" || { echo "FAIL: status.toml"; exit 1; }
rows=$(h5dump -H -d /dde/time "$tmp/r/results.h5" | grep -o 'DATASPACE  SIMPLE { ( [0-9]*' | grep -o '[0-9]*$')
[ "$rows" -ge 101 ] || { echo "FAIL: results.h5 has $rows rows, expected >= 101 (t = 0..1 at 100 Hz)"; exit 1; }
"$FETALSIM" resume "$tmp/r" --quiet > "$tmp/out2" 2> "$tmp/err2"
rc=$?
grep -q "from t = 1 " "$tmp/out2" || { echo "FAIL: resume did not start from the t = 1 checkpoint: $(cat "$tmp/out2")"; exit 1; }
[ "$rc" -eq 1 ] || { echo "FAIL: resumed run exit $rc, expected 1"; exit 1; }
"$FETALSIM" run "$SCEN" --out "$tmp/n" "${args[@]}" --set solver.iteration=newton > /dev/null 2> "$tmp/errn"
rc=$?
[ "$rc" -eq 1 ] || { echo "FAIL: Newton: exit $rc, expected 1"; cat "$tmp/errn"; exit 1; }
grep -q "solver failure at t = 1.00.*CVode failed with CV_CONV_FAILURE" "$tmp/errn" \
  || { echo "FAIL: Newton: message: $(cat "$tmp/errn")"; exit 1; }
grep -q "CV_CONV_FAILURE.*is in dde:z" "$tmp/errn" || { echo "FAIL: Newton: the state is not named: $(cat "$tmp/errn")"; exit 1; }
echo "solver failure: exit 1, status recorded, the state named, $rows rows readable, checkpoint at t = 1 valid;" \
  "with Newton iteration CVODE's own failure (CV_CONV_FAILURE), exit 1"
