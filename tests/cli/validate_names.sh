#!/usr/bin/env bash
# `validate` (issue 22, item 5): every case name in its table's first column is one that
# `validate NAME` runs, and each such run prints rows of that case alone; a killed run's
# redirected output holds what it printed (stdout line-buffered): the header line is in the
# file while the run still runs.
set -eu
FETALSIM="$1"; SCEN="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$FETALSIM" validate > "$tmp/all.txt"
names=$(awk 'NR > 1 && /^[a-z]/ && $1 != "validate:" {print $1}' "$tmp/all.txt" | sort -u)
[ -n "$names" ] || { echo "FAIL: no case names"; exit 1; }
for n in $names; do
  "$FETALSIM" validate "$n" > "$tmp/one.txt" || { echo "FAIL: validate $n"; cat "$tmp/one.txt"; exit 1; }
  others=$(awk -v n="$n" 'NR > 1 && /^[a-z]/ && $1 != "validate:" && $1 != n' "$tmp/one.txt")
  [ -z "$others" ] || { echo "FAIL: validate $n printed other cases: $others"; exit 1; }
done
echo "validate: $(echo "$names" | wc -l) case names, each accepted by validate NAME"
"$FETALSIM" run "$SCEN" --out "$tmp/run" --duration 1000 --quiet > "$tmp/log.txt" 2>&1 &
pid=$!
for _ in $(seq 1 300); do
  [ -s "$tmp/log.txt" ] && break
  sleep 0.02
done
kill -9 "$pid" 2>/dev/null || true
wait "$pid" 2>/dev/null || true
grep -q "^run: " "$tmp/log.txt" || { echo "FAIL: a killed run's redirected log lacks its first line"; cat "$tmp/log.txt"; exit 1; }
echo "a killed run's redirected log holds its first lines"
