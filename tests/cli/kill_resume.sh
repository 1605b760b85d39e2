#!/usr/bin/env bash
# Kills at random moments, then resume, many times over: the results equal an uninterrupted
# run's, strictly (tests/tools/h5compare.py: names, shapes, dtypes, chunking, bytes).
#
# Odd attempts kill inside a write: FETALSIM_FAULT_KILL_AT_WRITE=k sends SIGKILL at the
# process's k-th write of results.h5 or of its journal (odd k after writing half of it), so
# these land inside flushes, the file's creation and resume's truncation, by construction.
# Even attempts send SIGKILL from outside at a random moment (stepping, a flush, a checkpoint
# being written, startup): m = 0 or 1 new checkpoints after the start, then 0-39 ms. k and the delays come from bash's RANDOM, seeded.
# The first attempt is `run` (a kill before its first checkpoint leaves a folder that `resume`
# starts again from t = 0); the others are `resume`. A last `resume` without faults completes
# the run.
#
# usage: kill_resume.sh FETALSIM SCENARIO DURATION ATTEMPTS SEED [--set key=value]...
set -u
FETALSIM="$1"; SCEN="$2"; DUR="$3"; ATTEMPTS="$4"; SEED="$5"; shift 5
COMPARE="$(cd "$(dirname "$0")/../tools" && pwd)/h5compare.py"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
args=(--duration "$DUR" --quiet "$@")
"$FETALSIM" run "$SCEN" --out "$tmp/full" "${args[@]}" > /dev/null || { echo "FAIL: the reference run failed"; exit 1; }

RANDOM=$SEED
killed=0 in_write=0 timed=0 journals=0 restarts=0 recovered=0
for i in $(seq 1 "$ATTEMPTS"); do
  if [ "$i" -eq 1 ]; then cmd=(run "$SCEN" --out "$tmp/cut" "${args[@]}"); else cmd=(resume "$tmp/cut" --quiet); fi
  if [ "$i" -gt 1 ] && ! ls "$tmp/cut/checkpoints"/checkpoint_*.bin > /dev/null 2>&1; then
    restarts=$((restarts + 1))  # no checkpoint yet: this resume starts the run again
  fi
  if (( i % 2 == 1 )); then
    k=$(( RANDOM % 100 + 1 ))
    [ "$i" -eq 1 ] && k=$(( RANDOM % 20 + 1 ))  # inside the creation of results.h5
    FETALSIM_FAULT_KILL_AT_WRITE=$k "$FETALSIM" "${cmd[@]}" > "$tmp/out" 2> "$tmp/err" &
    pid=$!
    wait "$pid" 2> /dev/null
    rc=$?
    what="kill at write $k"
  else
    # After m = 0 or 1 new checkpoints and then d ms, so that each attempt advances the run by
    # about a checkpoint interval whatever the machine's speed.
    m=$(( RANDOM % 2 )); ms=$(( RANDOM % 40 ))
    newest() { ls "$tmp/cut/checkpoints" 2> /dev/null | grep -E '^checkpoint_[0-9]+\.bin$' | tail -1; }
    last=$(newest)
    "$FETALSIM" "${cmd[@]}" > "$tmp/out" 2> "$tmp/err" &
    pid=$!
    seen=0
    for _ in $(seq 1 6000); do
      [ "$seen" -ge "$m" ] && break
      kill -0 "$pid" 2> /dev/null || break
      now=$(newest)
      if [ "$now" != "$last" ]; then seen=$((seen + 1)); last=$now; fi
      sleep 0.005
    done
    sleep "$(printf '0.%03d' "$ms")"
    kill -9 "$pid" 2> /dev/null
    wait "$pid" 2> /dev/null
    rc=$?
    what="kill $ms ms after $m new checkpoints"
  fi
  case "$rc" in
    137)
      killed=$((killed + 1))
      if (( i % 2 == 1 )); then in_write=$((in_write + 1)); else timed=$((timed + 1)); fi
      if [ -e "$tmp/cut/results.h5.journal" ]; then
        journals=$((journals + 1))
        # The first few: `recover` alone (on a copy) makes the file readable, each row equal
        # to the uninterrupted run's.
        if [ "$journals" -le 4 ]; then
          rm -rf "$tmp/copy"; cp -r "$tmp/cut" "$tmp/copy"
          "$FETALSIM" recover "$tmp/copy" > /dev/null 2> "$tmp/err" || {
            echo "FAIL: recover after attempt $i ($what): $(head -c 400 "$tmp/err")"; exit 1; }
          [ -e "$tmp/copy/results.h5.journal" ] && { echo "FAIL: recover left the journal"; exit 1; }
          if [ -s "$tmp/copy/results.h5" ]; then
            /usr/bin/python3 - "$tmp/full/results.h5" "$tmp/copy/results.h5" <<'PY' || { echo "FAIL: recovered file after attempt $i ($what)"; exit 1; }
import sys, h5py, numpy as np
with h5py.File(sys.argv[1], "r") as ref, h5py.File(sys.argv[2], "r") as cut:
    names = []
    cut.visititems(lambda n, o: names.append(n) if isinstance(o, h5py.Dataset) else None)
    for n in names:
        a, b = ref[n], cut[n]
        assert b.shape[1:] == a.shape[1:] and b.shape[0] <= a.shape[0], (n, a.shape, b.shape)
        if not n.startswith("solver/"):
            assert np.array_equal(a[: b.shape[0]].view(np.uint8), b[()].view(np.uint8)), n
PY
            recovered=$((recovered + 1))
          fi
        fi
      fi
      ;;
    0) ;;  # the process finished before the kill
    *) echo "FAIL: attempt $i ($what): exit $rc: $(head -c 600 "$tmp/err")"; exit 1 ;;
  esac
done
"$FETALSIM" resume "$tmp/cut" --quiet > /dev/null 2> "$tmp/err" || {
  echo "FAIL: the last resume failed: $(head -c 600 "$tmp/err")"; exit 1; }
[ -e "$tmp/cut/results.h5.journal" ] && { echo "FAIL: a journal is left after the run completed"; exit 1; }
echo "$killed kills ($in_write inside a write, $timed at a random moment; $journals left an interrupted" \
     "modification to roll back, $recovered of them checked readable after \`recover\`; $restarts restarts from t = 0), then resumed"
[ "$recovered" -ge 2 ] || { echo "FAIL: fewer than 2 interrupted flushes were checked after recover"; exit 1; }
[ "$restarts" -ge 1 ] || { echo "FAIL: no kill before the first checkpoint (seed $SEED)"; exit 1; }
[ "$killed" -ge 20 ] || { echo "FAIL: only $killed of $ATTEMPTS attempts killed the process (the run ended first)"; exit 1; }
/usr/bin/python3 "$COMPARE" "$tmp/full/results.h5" "$tmp/cut/results.h5" || {
  echo "FAIL: the resumed results differ from the uninterrupted run's"; exit 1; }
echo "results equal the uninterrupted run's (strict comparison)"
