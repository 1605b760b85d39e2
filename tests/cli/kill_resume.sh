#!/usr/bin/env bash
# Kills at random moments, then resume, many times over: the results equal an uninterrupted
# run's, strictly (tests/tools/h5compare.py: names, shapes, dtypes, chunking, bytes).
#
# Odd attempts kill inside a write: FETALSIM_FAULT_KILL_AT_WRITE=k sends SIGKILL at the
# process's k-th write of results.h5 or of its journal (odd k after writing half of it), so
# these land inside flushes, the file's creation and resume's truncation, by construction.
# Even attempts send SIGKILL from outside after a random delay (any moment: stepping, a flush,
# a checkpoint being written, startup). k and the delays come from bash's RANDOM, seeded.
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
killed=0 in_write=0 timed=0 journals=0 restarts=0
for i in $(seq 1 "$ATTEMPTS"); do
  if [ "$i" -eq 1 ]; then cmd=(run "$SCEN" --out "$tmp/cut" "${args[@]}"); else cmd=(resume "$tmp/cut" --quiet); fi
  if [ "$i" -gt 1 ] && ! ls "$tmp/cut/checkpoints"/checkpoint_*.bin > /dev/null 2>&1; then
    restarts=$((restarts + 1))  # no checkpoint yet: this resume starts the run again
  fi
  if (( i % 2 == 1 )); then
    k=$(( RANDOM % 150 + 1 ))
    [ "$i" -eq 1 ] && k=$(( RANDOM % 20 + 1 ))  # inside the creation of results.h5
    FETALSIM_FAULT_KILL_AT_WRITE=$k "$FETALSIM" "${cmd[@]}" > "$tmp/out" 2> "$tmp/err" &
    pid=$!
    wait "$pid" 2> /dev/null
    rc=$?
    what="kill at write $k"
  else
    ms=$(( RANDOM % 700 + 20 ))
    "$FETALSIM" "${cmd[@]}" > "$tmp/out" 2> "$tmp/err" &
    pid=$!
    sleep "$(printf '0.%03d' "$ms")"
    kill -9 "$pid" 2> /dev/null
    wait "$pid" 2> /dev/null
    rc=$?
    what="kill after ${ms} ms"
  fi
  case "$rc" in
    137)
      killed=$((killed + 1))
      if (( i % 2 == 1 )); then in_write=$((in_write + 1)); else timed=$((timed + 1)); fi
      [ -e "$tmp/cut/results.h5.journal" ] && journals=$((journals + 1))
      ;;
    0) ;;  # the process finished before the kill
    *) echo "FAIL: attempt $i ($what): exit $rc: $(head -c 600 "$tmp/err")"; exit 1 ;;
  esac
done
"$FETALSIM" resume "$tmp/cut" --quiet > /dev/null 2> "$tmp/err" || {
  echo "FAIL: the last resume failed: $(head -c 600 "$tmp/err")"; exit 1; }
[ -e "$tmp/cut/results.h5.journal" ] && { echo "FAIL: a journal is left after the run completed"; exit 1; }
echo "$killed kills ($in_write inside a write, $timed at a random moment; $journals left an interrupted" \
     "modification to roll back; $restarts restarts from t = 0), then resumed"
[ "$restarts" -ge 1 ] || { echo "FAIL: no kill before the first checkpoint (seed $SEED)"; exit 1; }
[ "$killed" -ge 20 ] || { echo "FAIL: only $killed of $ATTEMPTS attempts killed the process (the run ended first)"; exit 1; }
/usr/bin/python3 "$COMPARE" "$tmp/full/results.h5" "$tmp/cut/results.h5" || {
  echo "FAIL: the resumed results differ from the uninterrupted run's"; exit 1; }
echo "results equal the uninterrupted run's (strict comparison)"
