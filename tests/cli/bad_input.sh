#!/usr/bin/env bash
# Bad input: each case must exit with code 2 and print one line naming what is wrong.
set -u
FETALSIM="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
expect() {  # expect NAME PATTERN -- command...
  local name="$1" pattern="$2"
  shift 3
  local out rc
  out=$("$@" 2>&1 >/dev/null)
  rc=$?
  if [ "$rc" -ne 2 ]; then echo "FAIL $name: exit $rc, expected 2 ($out)"; fail=1; return; fi
  if ! grep -q -- "$pattern" <<<"$out"; then echo "FAIL $name: message '$out' lacks '$pattern'"; fail=1; return; fi
  if [ "$(wc -l <<<"$out")" -ne 1 ]; then echo "FAIL $name: message is not one line: $out"; fail=1; return; fi
  echo "ok   $name: $out"
}
printf '[solver]\nrtol = = 1\n' > "$tmp/malformed.toml"
printf '[solver]\nrtoll = 1e-6\n' > "$tmp/unknown.toml"
printf '[solver]\nrtol = 5.0\n' > "$tmp/range.toml"
printf '[solver]\nmax_steps = "five"\n' > "$tmp/type.toml"
printf '[model]\nkind = "delay_equation"\n' > "$tmp/good.toml"
expect malformed   "malformed.toml:2:" -- "$FETALSIM" run "$tmp/malformed.toml" --out "$tmp/o1"
expect unknown_key "'solver.rtoll' is unknown" -- "$FETALSIM" run "$tmp/unknown.toml" --out "$tmp/o2"
expect out_of_range "'solver.rtol' = 5.0 is out of range: must be a number in \[1e-14, 0.1\]" -- "$FETALSIM" run "$tmp/range.toml" --out "$tmp/o3"
expect wrong_type  "'solver.max_steps' must be an integer" -- "$FETALSIM" run "$tmp/type.toml" --out "$tmp/o4"
expect missing_file "cannot open the scenario file" -- "$FETALSIM" run "$tmp/nope.toml" --out "$tmp/o5"
expect bad_set     "'run.duration' = -1.0 is out of range" -- "$FETALSIM" run "$tmp/good.toml" --set run.duration=-1.0 --out "$tmp/o6"
expect unknown_set "'foo.bar' is unknown" -- "$FETALSIM" info "$tmp/good.toml" --set foo.bar=1
expect resume_nothing "no scenario.toml" -- "$FETALSIM" resume "$tmp/empty"
expect unknown_case "unknown case 'nope'" -- "$FETALSIM" validate nope
# A command-line usage error (CLI11 adds a --help hint line): exit 2.
"$FETALSIM" run > /dev/null 2>&1; rc=$?
if [ "$rc" -ne 2 ]; then echo "FAIL usage: exit $rc, expected 2"; fail=1; else echo "ok   usage error: exit 2"; fi
# Nothing was created for the rejected runs.
for d in o1 o2 o3 o4 o5 o6; do
  if [ -e "$tmp/$d" ]; then echo "FAIL: rejected run left $tmp/$d"; fail=1; fi
done
exit $fail
