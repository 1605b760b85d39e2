#!/usr/bin/env bash
# What `resume` refuses and what it does with an unfinished folder: each refusal exits 2 with
# one line naming the problem and leaves results.h5 exactly as it was.
#   - a folder killed before its first checkpoint is started again from t = 0 by `resume`
#     (and `run` into it says so);
#   - `resume --duration` below the time the run has reached;
#   - an edited scenario.toml (the changed key named) or an edited model file (named);
#   - a second writer while a run is in progress (the folder is locked);
#   - a file checkpoint_N.bin.bak is not a checkpoint.
set -u
FETALSIM="$1"; ROOT="$2"
COMPARE="$ROOT/tests/tools/h5compare.py"
tmp=$(mktemp -d)
trap 'kill -9 $bg 2> /dev/null; rm -rf "$tmp"' EXIT
bg=""
fail=0
expect2() {  # expect2 NAME PATTERN -- command...: exit 2, one line matching PATTERN
  local name="$1" pattern="$2"; shift 3
  local out rc
  out=$("$@" 2>&1 >/dev/null); rc=$?
  if [ "$rc" -ne 2 ]; then echo "FAIL $name: exit $rc, expected 2 ($out)"; fail=1; return; fi
  if ! grep -q -- "$pattern" <<< "$out"; then echo "FAIL $name: '$out' lacks '$pattern'"; fail=1; return; fi
  if [ "$(wc -l <<< "$out")" -ne 1 ]; then echo "FAIL $name: not one line: $out"; fail=1; return; fi
  echo "ok   $name: ${out:0:300}"
}
same() {  # same NAME A B: strictly equal files
  /usr/bin/python3 "$COMPARE" --quiet "$2" "$3" || { echo "FAIL $1: results.h5 changed"; fail=1; }
}

# A model file next to its scenario, so that both can be edited.
cp "$ROOT/models/examples/arm.toml" "$tmp/arm.toml"
sed "s|^file = .*|file = \"$tmp/arm.toml\"|" "$ROOT/scenarios/example_arm.toml" > "$tmp/arm_scenario.toml"
grep -q "^file = \"$tmp/arm.toml\"" "$tmp/arm_scenario.toml" || { echo "FAIL: could not point the scenario at the copy"; exit 1; }
sets=(--quiet --duration 1 --set output.checkpoint_interval=0.25)
"$FETALSIM" run "$tmp/arm_scenario.toml" --out "$tmp/ref" "${sets[@]}" > /dev/null || { echo "FAIL: reference run"; exit 1; }

# 1. Killed before its first checkpoint (inside the creation of results.h5).
FETALSIM_FAULT_KILL_AT_WRITE=3 "$FETALSIM" run "$tmp/arm_scenario.toml" --out "$tmp/early" "${sets[@]}" > /dev/null 2>&1 &
wait $! 2> /dev/null
[ -e "$tmp/early/checkpoints/checkpoint_00000001.bin" ] && { echo "FAIL: the early kill came after a checkpoint"; fail=1; }
expect2 run_into_unfinished "resume .* continues it, from t = 0 if it has no checkpoint yet" -- \
  "$FETALSIM" run "$tmp/arm_scenario.toml" --out "$tmp/early" "${sets[@]}"
out=$("$FETALSIM" resume "$tmp/early" --quiet 2>&1)
if [ $? -ne 0 ] || ! grep -q "has no checkpoint yet: starting it again from t = 0" <<< "$out"; then
  echo "FAIL: resume of a folder without a checkpoint: $out"; fail=1
else
  same restarted "$tmp/ref/results.h5" "$tmp/early/results.h5"
  grep -q '^\[\[restart\]\]' "$tmp/early/provenance.toml" || { echo "FAIL: provenance lacks the restart"; fail=1; }
  echo "ok   a folder killed before its first checkpoint: resume started it again, equal to an uninterrupted run"
fi

# 2. --duration below the time reached (the run is complete at t = 1).
cp -r "$tmp/ref" "$tmp/work"
expect2 duration_below "--duration 0.5 is below the time the run has reached (t = 1 s" -- \
  "$FETALSIM" resume "$tmp/work" --duration 0.5
same duration_below "$tmp/ref/results.h5" "$tmp/work/results.h5"
grep -q '^duration = 1.0' "$tmp/work/scenario.toml" || { echo "FAIL: scenario.toml's duration was rewritten"; fail=1; }

# 2b. A resume of a complete run does nothing and says so: no [[resume]] entry (issue 22, item 5).
before=$(grep -c '^\[\[resume\]\]' "$tmp/work/provenance.toml" || true)
out=$("$FETALSIM" resume "$tmp/work" 2>&1) || { echo "FAIL: resume of a complete run: $out"; fail=1; }
grep -q "the run is complete (t = 1 s); pass --duration to extend it" <<< "$out" || { echo "FAIL: complete run: $out"; fail=1; }
after=$(grep -c '^\[\[resume\]\]' "$tmp/work/provenance.toml" || true)
[ "$before" = "$after" ] || { echo "FAIL: a no-op resume added a [[resume]] entry ($before -> $after)"; fail=1; }
same complete_noop "$tmp/ref/results.h5" "$tmp/work/results.h5"
echo "ok   a resume of a complete run: nothing done, nothing recorded"

# 3. Edited inputs.
sed -i 's/^rtol = .*/rtol = 1e-05  # edited/' "$tmp/work/scenario.toml"
expect2 edited_scenario "the run's inputs changed since checkpoint_0000000.\.bin was written (solver.rtol: .* -> 1e-05)" -- \
  "$FETALSIM" resume "$tmp/work" --duration 2
same edited_scenario "$tmp/ref/results.h5" "$tmp/work/results.h5"
cp "$tmp/ref/scenario.toml" "$tmp/work/scenario.toml"
was=$(stat -c %s "$tmp/arm.toml")
printf '\n# an edit\n' >> "$tmp/arm.toml"
now=$(stat -c %s "$tmp/arm.toml")
expect2 edited_model "inputs changed .*the file \"$tmp/arm.toml\" changed ($was bytes -> $now bytes)" -- "$FETALSIM" resume "$tmp/work" --duration 2
same edited_model "$tmp/ref/results.h5" "$tmp/work/results.h5"
cp "$ROOT/models/examples/arm.toml" "$tmp/arm.toml"

# 4. checkpoint_N.bin.bak is not a checkpoint: resume takes the newest real one.
newest=$(ls "$tmp/work/checkpoints" | sort | tail -1)
cp "$tmp/work/checkpoints/$newest" "$tmp/work/checkpoints/checkpoint_00000099.bin.bak"
out=$("$FETALSIM" resume "$tmp/work" --duration 1.5 --quiet 2>&1) || { echo "FAIL: resume with a .bak file: $out"; fail=1; }
grep -q "($newest)" <<< "$out" && echo "ok   checkpoint_00000099.bin.bak ignored: resumed from $newest" || {
  echo "FAIL: resume did not start from $newest: $out"; fail=1; }

# 5. One writer per folder: a second process is refused while the first runs.
"$FETALSIM" run "$tmp/arm_scenario.toml" --out "$tmp/busy" --quiet --duration 1000 > /dev/null 2>&1 &
bg=$!
for _ in $(seq 1 500); do [ -e "$tmp/busy/checkpoints" ] && break; sleep 0.02; done
expect2 second_writer "another fetalsim process (pid $bg) is writing to this run folder" -- "$FETALSIM" resume "$tmp/busy"
expect2 second_run "holds a run already" -- "$FETALSIM" run "$tmp/arm_scenario.toml" --out "$tmp/busy"
kill -9 $bg 2> /dev/null; wait $bg 2> /dev/null; bg=""
exit $fail
