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
# A directory is not a scenario file (it read as an empty file: the default model ran).
mkdir -p "$tmp/adir"
expect directory "adir/: is a directory, not a scenario file" -- "$FETALSIM" run "$tmp/adir/" --out "$tmp/o7"
# --duration and --seed, when given, always go through the keys' range checks (negative, 0 and
# nan were taken for "not given").
expect duration_negative "--duration: key 'run.duration' = -5.0 is out of range: must be a number in \[1e-09, 1e+07\] s" -- \
  "$FETALSIM" run "$tmp/good.toml" --duration -5 --out "$tmp/o8"
expect duration_zero "'run.duration' = 0.0 is out of range" -- "$FETALSIM" run "$tmp/good.toml" --duration 0 --out "$tmp/o9"
expect duration_nan "'run.duration' = nan is out of range" -- "$FETALSIM" run "$tmp/good.toml" --duration nan --out "$tmp/o10"
expect seed_negative "--seed: key 'run.seed' = -1 is out of range: must be an integer in \[0, 9000000000000000\]" -- \
  "$FETALSIM" run "$tmp/good.toml" --seed -1 --out "$tmp/o11"
expect resume_duration_negative "'run.duration' = -5.0 is out of range" -- "$FETALSIM" resume "$tmp/empty" --duration -5
expect resume_duration_zero "'run.duration' = 0.0 is out of range" -- "$FETALSIM" resume "$tmp/empty" --duration 0
expect resume_duration_nan "'run.duration' = nan is out of range" -- "$FETALSIM" resume "$tmp/empty" --duration nan
# A table, an array or a date where a value is expected; an empty inline table; an empty table
# that holds no key (all were taken for "not set").
printf '[solver]\nrtol = {}\n' > "$tmp/table_value.toml"
printf 'solver = {}\n' > "$tmp/empty_table.toml"
printf '[solver]\nrtol = [1e-6]\n' > "$tmp/array_value.toml"
printf '[run]\nduration = 1979-05-27\n' > "$tmp/date_value.toml"
printf '[nosuch]\n' > "$tmp/unknown_table.toml"
expect table_value "key 'solver.rtol' expects a value, a number in \[1e-14, 0.1\], not a table" -- \
  "$FETALSIM" run "$tmp/table_value.toml" --out "$tmp/o12"
expect empty_table "key 'solver' = {} is an empty table: a value is expected" -- "$FETALSIM" run "$tmp/empty_table.toml" --out "$tmp/o13"
expect array_value "key 'solver.rtol' expects a value, a number in \[1e-14, 0.1\], not an array" -- \
  "$FETALSIM" info "$tmp/array_value.toml"
expect date_value "key 'run.duration' expects a value, .*, not a date" -- "$FETALSIM" info "$tmp/date_value.toml"
expect unknown_table "key 'nosuch' is unknown" -- "$FETALSIM" info "$tmp/unknown_table.toml"
expect set_table "key 'solver.rtol' expects a value, .*, not a table" -- "$FETALSIM" info "$tmp/good.toml" --set 'solver.rtol={}'
# Too small to compute with: below the smallest positive duration, or subnormal.
printf '[run]\nduration = 1e-320\n' > "$tmp/tiny.toml"
printf '[solver]\nmax_step = 1e-320\n' > "$tmp/subnormal.toml"
expect tiny_duration "'run.duration' = 1e-320 is out of range: must be a number in \[1e-09, 1e+07\] s" -- \
  "$FETALSIM" run "$tmp/tiny.toml" --out "$tmp/o14"
expect subnormal "'solver.max_step' = 1e-320 is out of range: .*not subnormal" -- "$FETALSIM" info "$tmp/subnormal.toml"
# One --set, one key: a line break would make TOML read a second key, silently dropped.
expect set_newline "--set 'run.duration=1[\]nrun.seed=2': holds a line break" -- \
  "$FETALSIM" info "$tmp/good.toml" --set "$(printf 'run.duration=1\nrun.seed=2')"
# Seeds: out of range as the user wrote them (not through a double); big seeds in range exactly.
expect seed_huge "--seed: key 'run.seed' = 99999999999999999999 is out of range: must be an integer in \[0, 9000000000000000\]" -- \
  "$FETALSIM" run "$tmp/good.toml" --seed 99999999999999999999 --out "$tmp/o15"
expect seed_above_max "'run.seed' = 9000000000000001 is out of range" -- "$FETALSIM" run "$tmp/good.toml" --seed 9000000000000001 --out "$tmp/o16"
expect seed_set_huge "'run.seed' = 18446744073709551616 is out of range" -- \
  "$FETALSIM" run "$tmp/good.toml" --set run.seed=18446744073709551616 --out "$tmp/o17"
if "$FETALSIM" run "$tmp/good.toml" --seed 8999999999999999 --duration 0.01 --quiet --out "$tmp/bigseed" > /dev/null 2>&1 &&
   grep -q '^seed = 8999999999999999 ' "$tmp/bigseed/scenario.toml" && grep -q '^seed = 8999999999999999$' "$tmp/bigseed/provenance.toml"; then
  echo "ok   big seed: 8999999999999999 recorded exactly"
else
  echo "FAIL big seed: not run or not recorded exactly"; fail=1
fi
# Too large or too deep for the TOML parser (a dotted key 50,000 levels deep overflowed its stack).
python3 -c "print('a.' * 50000 + 'a = 1')" > "$tmp/deep.toml"
python3 -c "print('[' + 'a.' * 50000 + 'a]')" > "$tmp/deep_header.toml"
python3 -c "print('x = ' + '[' * 70 + ']' * 70)" > "$tmp/deep_array.toml"
head -c 2000000 /dev/zero | tr '\0' '#' > "$tmp/huge.toml"
expect deep_key "deep.toml:1: nested deeper than 64 levels" -- "$FETALSIM" run "$tmp/deep.toml" --out "$tmp/o18"
expect deep_header "deep_header.toml:1: nested deeper than 64 levels" -- "$FETALSIM" info "$tmp/deep_header.toml"
expect deep_array "deep_array.toml:1: nested deeper than 64 levels" -- "$FETALSIM" info "$tmp/deep_array.toml"
expect deep_set "--set:1: nested deeper than 64 levels" -- "$FETALSIM" info "$tmp/good.toml" --set "run.duration=$(python3 -c "print('{a=' * 100)")"
expect huge_file "huge.toml: the scenario file is larger than the limit of 1048576 bytes" -- "$FETALSIM" info "$tmp/huge.toml"
# Long user text is quoted cut to 200 bytes, with its full length.
python3 -c "print('[model]\nkind = \"' + 'x' * 100000 + '\"')" > "$tmp/long_value.toml"
expect long_value "got \"x*… (100002 bytes in all)" -- "$FETALSIM" info "$tmp/long_value.toml"
out=$("$FETALSIM" info "$tmp/long_value.toml" 2>&1 >/dev/null)
if [ "${#out}" -gt 500 ]; then echo "FAIL long_value: message of ${#out} characters"; fail=1; fi
# semi_implicit_euler's step: > 0, and below the smallest delay (delayed_feedback's is 0.05 s).
printf '[model]\nkind = "delayed_feedback"\nfile = "%s"\n[solver]\nmethod = "semi_implicit_euler"\n' \
  "$(cd "$(dirname "$0")/../.." && pwd)/models/validation/oscillator.toml" > "$tmp/euler.toml"
expect fixed_step_zero "'solver.fixed_step' = 0 is out of range" -- \
  "$FETALSIM" run "$tmp/euler.toml" --set solver.fixed_step=0 --out "$tmp/o19"
expect fixed_step_delay "'solver.fixed_step' = 0.06 must be below the smallest delay of the model, 0.05 s" -- \
  "$FETALSIM" run "$tmp/euler.toml" --set solver.fixed_step=0.06 --out "$tmp/o20"
# A command-line usage error (CLI11 adds a --help hint line): exit 2.
"$FETALSIM" run > /dev/null 2>&1; rc=$?
if [ "$rc" -ne 2 ]; then echo "FAIL usage: exit $rc, expected 2"; fail=1; else echo "ok   usage error: exit 2"; fi
# Nothing was created for the rejected runs.
for d in o1 o2 o3 o4 o5 o6 o7 o8 o9 o10 o11 o12 o13 o14 o15 o16 o17 o18 o19 o20; do
  if [ -e "$tmp/$d" ]; then echo "FAIL: rejected run left $tmp/$d"; fail=1; fi
done
exit $fail
