#!/usr/bin/env bash
# The learned-weight matrices (circuit_params/W_alpha, W_no) across an abrupt exit and a
# resume of a one-joint run: the interrupted file is readable and holds the snapshots of its
# last flush, and the resumed file equals an uninterrupted run's. The comparison is strict
# (tests/tools/h5compare.py: every object's name, shape, dtype, chunking, filters and bytes,
# and the attributes), because h5diff passes datasets that differ in shape. /solver/stats
# included: with Newton + SPGMR (this scenario's solver) the linear solver's counters survive
# CVodeReInit (DESIGN.md pitfall 11), which once counted them twice after every restart, so a
# resumed run's statistics differed.
set -eu
FETALSIM="$1"; SCEN="$2"
H5COMPARE=(/usr/bin/python3 "$(dirname "$0")/../tools/h5compare.py")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
sets=(--duration 3 --quiet --set output.checkpoint_interval=1.0 --set output.circuit_params.rate=10)
"$FETALSIM" run "$SCEN" --out "$tmp/full" "${sets[@]}" > /dev/null
set +e
"$FETALSIM" run "$SCEN" --out "$tmp/cut" "${sets[@]}" --abort-after-checkpoint 2 > /dev/null 2>&1
rc=$?
set -e
[ "$rc" -eq 137 ] || { echo "FAIL: the aborted run exited $rc, not 137"; exit 1; }
/usr/bin/python3 - "$tmp/cut/results.h5" <<'PY' || { echo "FAIL: interrupted file"; exit 1; }
import sys, h5py
with h5py.File(sys.argv[1], "r") as f:
    g = f["circuit_params"]
    # Flushed at checkpoint 2 (t = 2 s): snapshots at 0, 0.1, ..., 2 s.
    assert len(g["time"]) == 21, len(g["time"])
    for m in ("W_alpha", "W_no"):
        assert g[m].shape[0] == 21 and g[m].chunks == (1,) + g[m].shape[1:], (m, g[m].shape, g[m].chunks)
PY
"$FETALSIM" resume "$tmp/cut" --quiet > /dev/null
"${H5COMPARE[@]}" "$tmp/full/results.h5" "$tmp/cut/results.h5"
n=$(/usr/bin/python3 -c 'import sys, h5py; print(len(h5py.File(sys.argv[1], "r")["circuit_params/time"]))' \
  "$tmp/full/results.h5")
[ "$n" = "31" ] || { echo "FAIL: $n weight snapshots, expected 31"; exit 1; }
echo "resumed file equals the uninterrupted one, $n weight snapshots"
