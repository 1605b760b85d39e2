#!/usr/bin/env bash
# The learned-weight matrices (circuit_params/W_alpha, W_no) across an abrupt exit and a
# resume of a one-joint run: the interrupted file is readable and holds the snapshots of its
# last flush, and the resumed file equals an uninterrupted run's. The comparison is strict
# (every object's name, shape, dtype, chunking and bytes, and the attributes), because h5diff
# passes datasets that differ in shape. /solver/stats included: with Newton + SPGMR (this
# scenario's solver) the linear solver's counters survive CVodeReInit (DESIGN.md pitfall 11),
# which once counted them twice after every restart, so a resumed run's statistics differed.
set -eu
FETALSIM="$1"; SCEN="$2"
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
/usr/bin/python3 - "$tmp/full/results.h5" "$tmp/cut/results.h5" <<'PY'
import sys, h5py, numpy as np

def objects(f):
    out = {}
    f.visititems(lambda name, obj: out.__setitem__(name, obj))
    return out

def attrs(obj):
    return {k: np.asarray(v).tolist() for k, v in obj.attrs.items()}

with h5py.File(sys.argv[1], "r") as a, h5py.File(sys.argv[2], "r") as b:
    oa, ob = objects(a), objects(b)
    assert sorted(oa) == sorted(ob), (sorted(set(oa) ^ set(ob)))
    for name, x in oa.items():
        y = ob[name]
        assert type(x) is type(y), name
        assert attrs(x) == attrs(y), name
        if isinstance(x, h5py.Dataset):
            assert (x.shape, x.dtype, x.chunks) == (y.shape, y.dtype, y.chunks), name
            vx, vy = x[()], y[()]
            assert vx.tobytes() == vy.tobytes(), name
    n = len(a["circuit_params/time"])
    assert n == 31, n
    print("resumed file equals the uninterrupted one:", len(oa), "objects,",
          n, "weight snapshots of", a["circuit_params/W_no"].shape[1:])
PY
