#!/usr/bin/env bash
# `fetalsim analyze` and `fetalsim compare` hand folder names to tools/analyze.py as arguments,
# never through a shell: a folder named with quotes and a command runs nothing, the tool sees
# the name as it is, and fetalsim exits with the tool's status.
set -u
FETALSIM="$1"; SRC="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
cd "$tmp"
name="x'; touch PWNED; '"
mkdir -p "$tmp/$name"
for cmd in analyze compare; do
  if [ "$cmd" = analyze ]; then dirs=("$tmp/$name"); else dirs=("$tmp/$name" "$tmp/$name"); fi
  "$FETALSIM" "$cmd" "${dirs[@]}" > out.txt 2> err.txt
  rc=$?
  /usr/bin/python3 "$SRC/tools/analyze.py" "$cmd" "${dirs[@]}" > /dev/null 2>&1
  want=$?
  if [ -e PWNED ]; then echo "FAIL $cmd: the folder name ran a command"; fail=1; rm -f PWNED; fi
  if [ "$rc" -ne "$want" ]; then echo "FAIL $cmd: exit $rc, the tool's is $want"; fail=1; fi
  if ! grep -qF -- "$name: no results.h5" err.txt; then echo "FAIL $cmd: the tool did not get the folder name: $(cat err.txt)"; fail=1; fi
  [ "$fail" -eq 0 ] && echo "ok   $cmd: exit $rc (the tool's), no command run"
done
exit $fail
