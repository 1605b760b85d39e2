#!/usr/bin/env bash
# A disk that fills up during a run: the run stops with exit 1 and a message naming the file
# and "No space left on device"; results.h5 reads back, every row it holds equal to the
# uninterrupted run's (no zeros where data was); no checkpoint is newer than the last complete
# flush; and once there is space again, `resume` completes the run, strictly equal to the
# uninterrupted run.
#   1. Injected: FETALSIM_FAULT_ENOSPC_AFTER=n makes results.h5's writes fail once n bytes
#      are written (at three budgets: inside the file's creation, early, late).
#   2. Real: a 1 MiB tmpfs that the run overfills, then grown to 64 MiB. Needs mount rights
#      (root); without them this part is reported as skipped and the test still runs part 1.
set -u
FETALSIM="$1"; SCEN="$2"
HERE="$(cd "$(dirname "$0")" && pwd)"
COMPARE="$HERE/../tools/h5compare.py"
tmp=$(mktemp -d)
mnt="$tmp/small"
cleanup() { mountpoint -q "$mnt" 2> /dev/null && umount "$mnt"; rm -rf "$tmp"; }
trap cleanup EXIT
args=(--duration 4 --quiet --set output.checkpoint_interval=0.5 --set output.q.rate=1000 --set output.u.rate=1000)
"$FETALSIM" run "$SCEN" --out "$tmp/full" "${args[@]}" > /dev/null || { echo "FAIL: reference run"; exit 1; }
fail=0

# check_cut NAME DIR: the state a failed run left, then a resume that completes it.
check_cut() {
  local name="$1" dir="$2"
  /usr/bin/python3 - "$tmp/full/results.h5" "$dir/results.h5" <<'PY' || { echo "FAIL $name: results.h5 after the failure"; fail=1; return; }
import sys, h5py, numpy as np
with h5py.File(sys.argv[1], "r") as ref, h5py.File(sys.argv[2], "r") as cut:
    names = []
    cut.visititems(lambda n, o: names.append(n) if isinstance(o, h5py.Dataset) else None)
    assert names, "no datasets"
    for n in names:
        a, b = ref[n], cut[n]
        assert b.shape[1:] == a.shape[1:] and b.shape[0] <= a.shape[0], (n, a.shape, b.shape)
        if n.startswith("solver/"):
            continue  # the counters at each flush: compared by the final strict comparison
        assert np.array_equal(a[: b.shape[0]].view(np.uint8), b[()].view(np.uint8)), n + " differs from the reference"
    print("  %s: results.h5 reads back: %d datasets, %d rows of q, every row equal to the reference's"
          % (sys.argv[2].split("/")[-2], len(names), cut["q/time"].shape[0]))
PY
  local last_flush
  last_flush=$(/usr/bin/python3 -c "import h5py,sys; f=h5py.File(sys.argv[1],'r'); s=f['solver/stats']; print('%.9g' % s[-1,0] if len(s) else 'none')" "$dir/results.h5")
  local out
  out=$("$FETALSIM" resume "$dir" --quiet 2> "$tmp/err") || { echo "FAIL $name: resume: $(head -c 400 "$tmp/err")"; fail=1; return; }
  local from
  from=$(sed -n 's/^resume: .* from t = \([^ ]*\) s .*/\1/p' <<< "$out")
  if [ -n "$from" ] && [ "$from" != "$last_flush" ]; then
    echo "FAIL $name: resumed from t = $from, but the last complete flush is at t = $last_flush"; fail=1; return
  fi
  /usr/bin/python3 "$COMPARE" --quiet "$tmp/full/results.h5" "$dir/results.h5" || {
    echo "FAIL $name: the resumed run differs from the uninterrupted one"; fail=1; return; }
  echo "ok   $name: resumed from ${from:-t = 0 (no checkpoint)} (last complete flush: $last_flush), equal to the uninterrupted run"
}

# 1. Injected faults.
size=$(stat -c %s "$tmp/full/results.h5")
for budget in 2000 $((size / 3)) $((size * 4 / 5)); do
  d="$tmp/inj$budget"
  FETALSIM_FAULT_ENOSPC_AFTER=$budget "$FETALSIM" run "$SCEN" --out "$d" "${args[@]}" > /dev/null 2> "$tmp/err"
  rc=$?
  msg=$(head -1 "$tmp/err")
  if [ "$rc" -ne 1 ] || ! grep -q "No space left on device" <<< "$msg" || ! grep -q "results.h5" <<< "$msg"; then
    echo "FAIL injected $budget: exit $rc, message: $msg"; fail=1; continue
  fi
  echo "ok   injected full disk after $budget bytes: exit 1: ${msg:0:200}"
  [ -e "$d/results.h5.journal" ] && { echo "FAIL injected $budget: the journal was not rolled back"; fail=1; }
  if [ "$budget" -eq 2000 ]; then
    # Inside the creation of the file: no results, no checkpoint; resume starts again.
    "$FETALSIM" resume "$d" --quiet > /dev/null 2> "$tmp/err" || { echo "FAIL: resume after a failed creation: $(cat "$tmp/err")"; fail=1; continue; }
    /usr/bin/python3 "$COMPARE" --quiet "$tmp/full/results.h5" "$d/results.h5" || { echo "FAIL: restarted run differs"; fail=1; continue; }
    echo "ok   injected $budget: resume started the run again, equal to the uninterrupted run"
  else
    check_cut "injected $budget" "$d"
  fi
done

# 2. A real file system that fills up.
mkdir -p "$mnt"
if mount -t tmpfs -o size=1m tmpfs "$mnt" 2> /dev/null; then
  "$FETALSIM" run "$SCEN" --out "$mnt/r" "${args[@]}" > /dev/null 2> "$tmp/err"
  rc=$?
  msg=$(head -1 "$tmp/err")
  if [ "$rc" -ne 1 ] || ! grep -q "No space left on device" <<< "$msg"; then
    echo "FAIL tmpfs: exit $rc, message: $msg"; fail=1
  else
    echo "ok   1 MiB file system full: exit 1: ${msg:0:200}"
    mount -o remount,size=64m "$mnt"
    check_cut "tmpfs, after growing it to 64 MiB" "$mnt/r"
  fi
else
  echo "skipped: a real full file system (no right to mount a tmpfs here)"
fi
exit $fail
