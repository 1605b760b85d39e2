#!/usr/bin/env bash
# `fetalsim study integrators` on the pendulum at a short horizon: one CSV row per
# configuration, every run ok, each adaptive family's error falls at least 10x from the
# loosest rtol to the tightest, the reference's own error estimate is below every
# configuration's error, the figure exists; bad input exits 2 naming what is wrong.
set -u
FETALSIM="$1"
SCENARIO="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0

if ! "$FETALSIM" study integrators "$SCENARIO" --out "$tmp/s" --horizon 0.5 --rtols 1e-4,1e-6,1e-8 \
    --steps 1e-3,1e-4 >"$tmp/out.txt" 2>"$tmp/err.txt"; then
  echo "FAIL: the study exited $?"; cat "$tmp/err.txt"; exit 1
fi
cat "$tmp/out.txt"
[ -s "$tmp/s/work_precision.png" ] || { echo "FAIL: no work_precision.png"; fail=1; }
/usr/bin/python3 - "$tmp/s" <<'PY' || fail=1
import csv, json, sys, collections
d = sys.argv[1]
rows = list(csv.DictReader(l for l in open(d + "/study.csv") if not l.startswith("#")))
meta = json.load(open(d + "/study.json"))
runs = [r for r in rows if not r["label"].startswith("reference")]
bad = 0
def fail(msg):
    global bad
    print("FAIL", msg); bad = 1
if [r["label"] for r in rows[:2]] != ["reference", "reference_half"]:
    fail("the first two rows are not the reference's")
labels = [r["label"] for r in runs]
if len(set(labels)) != len(labels):
    fail("a configuration has more than one row")
fams = collections.defaultdict(list)
for r in runs:
    if r["status"] != "ok":
        fail(f"{r['label']}: {r['status']} {r['message']}")
    if r["rtol"]:
        fams[r["family"]].append((float(r["rtol"]), float(r["err_state_rms"])))
for f in ["adams_fixed_point", "adams_newton_spgmr", "bdf_newton_spgmr", "bdf_newton_dense"]:
    if sorted(x for x, _ in fams.get(f, [])) != [1e-8, 1e-6, 1e-4]:
        fail(f"{f}: not one row per rtol: {fams.get(f)}")
for f, pts in fams.items():
    pts.sort()
    tight, loose = pts[0][1], pts[-1][1]
    print(f"{f}: state RMS error {loose:.3g} at rtol {pts[-1][0]:g}, {tight:.3g} at rtol {pts[0][0]:g}")
    if not tight * 10 <= loose:
        fail(f"{f}: the error did not fall 10x from rtol {pts[-1][0]:g} to {pts[0][0]:g}")
ref = meta["reference_error"]["state_rms"]
smallest = min(float(r["err_state_rms"]) for r in runs)
print(f"reference error estimate {ref:.3g}, smallest configuration error {smallest:.3g}")
if not ref < smallest:
    fail("the reference's error estimate is not below every configuration's error")
sys.exit(bad)
PY

expect() {  # expect NAME PATTERN -- command...
  local name="$1" pattern="$2"
  shift 3
  local out rc
  out=$("$@" 2>&1 >/dev/null)
  rc=$?
  if [ "$rc" -ne 2 ]; then echo "FAIL $name: exit $rc, expected 2 ($out)"; fail=1; return; fi
  if ! grep -q -- "$pattern" <<<"$out"; then echo "FAIL $name: message '$out' lacks '$pattern'"; fail=1; return; fi
  echo "ok   $name: $out"
}
expect unknown_method "unknown method family 'euler_forward'" -- \
  "$FETALSIM" study integrators "$SCENARIO" --out "$tmp/b1" --methods bdf_newton_dense,euler_forward
expect bad_config_key "'solver.rtoll' is unknown" -- \
  "$FETALSIM" study integrators "$SCENARIO" --out "$tmp/b2" --config "mine: solver.rtoll=1e-6"
expect bad_config_value "'solver.method'" -- \
  "$FETALSIM" study integrators "$SCENARIO" --out "$tmp/b3" --config "mine: solver.method=euler"
expect missing_scenario "nope.toml" -- "$FETALSIM" study integrators "$tmp/nope.toml" --out "$tmp/b4"
expect bad_rtol "'solver.rtol' = 5.0 is out of range" -- \
  "$FETALSIM" study integrators "$SCENARIO" --out "$tmp/b5" --rtols 1e-6,5
# A folder that holds a study is not written over (as `run` refuses a run folder).
sum_before=$(md5sum "$tmp/s/study.csv")
expect existing_study "holds a study already (study.csv)" -- \
  "$FETALSIM" study integrators "$SCENARIO" --out "$tmp/s" --horizon 0.5 --rtols 1e-4
[ "$(md5sum "$tmp/s/study.csv")" = "$sum_before" ] || { echo "FAIL existing_study: study.csv changed"; fail=1; }
# A family this build lacks is skipped with a note; asking for nothing but such families is an error.
if ! "$FETALSIM" keys | grep "semi_implicit_euler" > /dev/null; then
  expect only_absent "none of the families given (semi_implicit_euler" -- \
    "$FETALSIM" study integrators "$SCENARIO" --out "$tmp/b6" --methods semi_implicit_euler
fi
exit $fail
