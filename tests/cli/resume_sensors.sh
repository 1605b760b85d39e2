#!/usr/bin/env bash
# The skin's sensors integrated between steps (skin.sensors = between_steps) keep their states
# in the run's discrete data: a run that exits abruptly after its second checkpoint (no flush,
# as a kill) and is resumed gives the same datasets as one that never stopped, the sensors'
# output group included (compared strictly: tests/tools/h5compare.py).
set -eu
FETALSIM="$1"; SCEN="$2"
H5COMPARE=(/usr/bin/python3 "$(dirname "$0")/../tools/h5compare.py")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
args=(--duration 2 --set output.checkpoint_interval=0.5 --set skin.sensors=between_steps --set output.skin.rate=200 --quiet)
"$FETALSIM" run "$SCEN" --out "$tmp/full" "${args[@]}" > /dev/null
set +e
"$FETALSIM" run "$SCEN" --out "$tmp/cut" "${args[@]}" --abort-after-checkpoint 2 > /dev/null 2>&1
rc=$?
set -e
[ "$rc" -eq 137 ] || { echo "FAIL: the aborted run exited $rc, not 137"; exit 1; }
"$FETALSIM" resume "$tmp/cut" --quiet > /dev/null
"${H5COMPARE[@]}" "$tmp/full/results.h5" "$tmp/cut/results.h5"
/usr/bin/python3 - "$tmp/full/results.h5" <<'PY'
import sys, h5py
with h5py.File(sys.argv[1], "r") as f:
    n = f["skin/data"].shape
    assert n[0] == 401 and n[1] == 3 * 109, n
    assert f["skin/data"][()].max() > 0.1, "the sensors felt nothing"
PY
echo "sensors between steps: abrupt exit after checkpoint 2, resumed: equal to the uninterrupted run"
