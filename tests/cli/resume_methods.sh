#!/usr/bin/env bash
# Each integrator other than CVODE's: a run that exits abruptly after its first checkpoint
# (no flush, as a kill) and is resumed gives the same datasets as one that never stopped,
# /solver/stats included (tests/tools/h5compare.py: compared strictly).
set -eu
FETALSIM="$1"; SCEN="$2"
H5COMPARE=(/usr/bin/python3 "$(dirname "$0")/../tools/h5compare.py")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for m in rk_merson cpodes_bdf cpodes_adams semi_implicit_euler; do
  args=(--duration 2 --set output.checkpoint_interval=0.5 --set "solver.method=$m" --quiet)
  "$FETALSIM" run "$SCEN" --out "$tmp/full-$m" "${args[@]}" > /dev/null
  set +e
  "$FETALSIM" run "$SCEN" --out "$tmp/cut-$m" "${args[@]}" --abort-after-checkpoint 1 > /dev/null 2>&1
  rc=$?
  set -e
  [ "$rc" -eq 137 ] || { echo "FAIL $m: the aborted run exited $rc, not 137"; exit 1; }
  "$FETALSIM" resume "$tmp/cut-$m" --quiet > /dev/null
  "${H5COMPARE[@]}" "$tmp/full-$m/results.h5" "$tmp/cut-$m/results.h5"
  echo "$m: abrupt exit after checkpoint 1, resumed: equal to the uninterrupted run"
done
