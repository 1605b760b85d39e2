#!/usr/bin/env bash
# States integrated between steps keep their values in the run's discrete data: a run that exits
# abruptly after its second checkpoint (no flush, as a kill) and is resumed gives the same
# datasets as one that never stopped, the between-step states' output columns included
# (compared strictly: tests/tools/h5compare.py). KIND is what lives between steps:
#   skin      the skin's sensors (skin.sensors = between_steps; the skin group's columns)
#   spindles  the spindles (muscles.spindles = between_steps; the muscles group: their columns
#             follow all the solver's states, and they move)
# usage: resume_sensors.sh FETALSIM SCENARIO KIND
set -eu
FETALSIM="$1"; SCEN="$2"; KIND="$3"
H5COMPARE=(/usr/bin/python3 "$(dirname "$0")/../tools/h5compare.py")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
case "$KIND" in
  skin) what=(--set skin.sensors=between_steps --set output.skin.rate=200) ;;
  spindles) what=(--set muscles.spindles=between_steps --set output.muscles.rate=200) ;;
  *) echo "unknown kind $KIND"; exit 2 ;;
esac
args=(--duration 2 --set output.checkpoint_interval=0.5 "${what[@]}" --quiet)
"$FETALSIM" run "$SCEN" --out "$tmp/full" "${args[@]}" > /dev/null
set +e
"$FETALSIM" run "$SCEN" --out "$tmp/cut" "${args[@]}" --abort-after-checkpoint 2 > /dev/null 2>&1
rc=$?
set -e
[ "$rc" -eq 137 ] || { echo "FAIL: the aborted run exited $rc, not 137"; exit 1; }
"$FETALSIM" resume "$tmp/cut" --quiet > /dev/null
"${H5COMPARE[@]}" "$tmp/full/results.h5" "$tmp/cut/results.h5"
/usr/bin/python3 - "$tmp/full/results.h5" "$KIND" <<'PY'
import sys, h5py, numpy as np
with h5py.File(sys.argv[1], "r") as f:
    if sys.argv[2] == "skin":
        n = f["skin/data"].shape
        assert n[0] == 401 and n[1] == 3 * 109, n
        assert f["skin/data"][()].max() > 0.1, "the sensors felt nothing"
    else:
        cols = [c.decode() if isinstance(c, bytes) else c for c in f["muscles"].attrs["columns"]]
        data = f["muscles/data"][()]
        assert data.shape[0] == 401, data.shape
        y = [i for i, c in enumerate(cols) if c.endswith(".intrafusal")]
        ib = [i for i, c in enumerate(cols) if c.endswith(".ib_f3")]
        assert len(y) == len(ib) > 0 and min(y) > max(ib), cols[:12]
        assert np.ptp(data[:, y], axis=0).max() > 1e-5, "the spindles do not move"
PY
echo "$KIND between steps: abrupt exit after checkpoint 2, resumed: equal to the uninterrupted run"
