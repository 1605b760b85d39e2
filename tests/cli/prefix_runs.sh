#!/usr/bin/env bash
# A run is the start of a longer one (issue 22, item 1): the same scenario and seed for 1 s and
# for 2 s give the same samples bit for bit up to 1 s, and the 1 s run extended by `resume
# --duration 2` equals the 2 s run (tests/tools/h5compare.py, strictly). For CVODE (Adams) and a
# fixed-step method, with the checkpoints every 0.5 s (1 s a stop of both runs). With the
# checkpoints every 2 s, the end of the 1 s run is a stop of its own: every sample before its
# last step is still the 2 s run's bit for bit, and the last one within 1e-8 of the dataset's
# largest value (the scenario's rtol 1e-8).
set -eu
FETALSIM="$1"; SCEN="$2"
H5COMPARE=(/usr/bin/python3 "$(dirname "$0")/../tools/h5compare.py")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
prefix() {  # prefix SHORT LONG EXACT_TO_END: every dataset of SHORT's groups is LONG's first rows
  /usr/bin/python3 - "$1" "$2" "$3" <<'PY'
import sys, h5py, numpy as np
a, b, exact = h5py.File(sys.argv[1] + '/results.h5', 'r'), h5py.File(sys.argv[2] + '/results.h5', 'r'), sys.argv[3] == '1'
groups = [g for g in a if g != 'solver' and isinstance(a[g], h5py.Group)]
assert groups, 'no sampled groups'
for g in groups:
    ta, tb, da, db = a[g + '/time'][:], b[g + '/time'][:], a[g + '/data'][:], b[g + '/data'][:]
    n = len(ta)
    assert n > 10 and len(tb) > n, '%s: %d and %d samples' % (g, n, len(tb))
    m = n if exact else n - 1
    if not (ta.tobytes() == tb[:n].tobytes() and da[:m].tobytes() == db[:m].tobytes()):
        bad = np.nonzero(np.any(da[:m] != db[:m], axis=tuple(range(1, da.ndim))))[0]
        sys.exit('FAIL %s: differs from the longer run at t = %s' % (g, ta[bad[0]] if len(bad) else 'time'))
    if not exact:
        scale = max(1.0, float(np.max(np.abs(db[:n]))))
        d = float(np.max(np.abs(da[n - 1] - db[n - 1]))) / scale
        if not d <= 1e-8:
            sys.exit('FAIL %s: the last sample %.3g (relative to %.3g) from the longer run' % (g, d, scale))
    print('%s: %d samples, %s' % (g, n, 'all bit for bit' if exact else 'all but the last bit for bit (last within %.2g relative)' % d))
PY
}
for m in adams semi_implicit_euler; do
  extra=(--set "solver.method=$m")
  [ "$m" = semi_implicit_euler ] && extra+=(--set solver.fixed_step=1e-4)
  for ck in 0.5 2.0; do
    args=(--set "output.checkpoint_interval=$ck" "${extra[@]}" --quiet)
    "$FETALSIM" run "$SCEN" --out "$tmp/short-$m-$ck" --duration 1 "${args[@]}" > /dev/null
    "$FETALSIM" run "$SCEN" --out "$tmp/long-$m-$ck" --duration 2 "${args[@]}" > /dev/null
    echo "$m, checkpoints every $ck s:"
    if [ "$ck" = 0.5 ]; then
      prefix "$tmp/short-$m-$ck" "$tmp/long-$m-$ck" 1
      "$FETALSIM" resume "$tmp/short-$m-$ck" --duration 2 --quiet > /dev/null
      "${H5COMPARE[@]}" --ignore /solver "$tmp/long-$m-$ck/results.h5" "$tmp/short-$m-$ck/results.h5"
      echo "  the 1 s run resumed to 2 s: equal to the 2 s run"
    else
      prefix "$tmp/short-$m-$ck" "$tmp/long-$m-$ck" 0
    fi
  done
done
