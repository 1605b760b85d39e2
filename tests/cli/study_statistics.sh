#!/usr/bin/env bash
# `fetalsim study integrators --statistics` on the one-joint model, briefly: a run folder per
# configuration and seed, statistics.csv with the Jensen-Shannon distance (0..1 bits) of each
# configuration to the reference at the same seed and the reference's seed-to-seed spread,
# the figure; a bad seed exits 2.
set -u
FETALSIM="$1"
SCENARIO="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
if ! "$FETALSIM" study integrators "$SCENARIO" --out "$tmp/s" --statistics --seeds 1,2 --horizon 0.5 \
    --methods adams_newton_spgmr --rtols 1e-4 >"$tmp/out.txt" 2>&1; then
  echo "FAIL: the study exited $?"; tail -20 "$tmp/out.txt"; exit 1
fi
grep "^study:" "$tmp/out.txt"
for d in reference_s1 reference_s2 adams_newton_spgmr_rtol0.0001_s1 adams_newton_spgmr_rtol0.0001_s2; do
  [ -s "$tmp/s/runs/$d/results.h5" ] || { echo "FAIL: no run folder $d"; fail=1; }
done
[ -s "$tmp/s/statistics.png" ] || { echo "FAIL: no statistics.png"; fail=1; }
/usr/bin/python3 - "$tmp/s/statistics.csv" <<'PY' || fail=1
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
bad = 0
if sorted((r["label"], r["seed"]) for r in rows) != sorted(
        [("reference", "1"), ("reference", "2"), ("adams_newton_spgmr_rtol0.0001", "1"), ("adams_newton_spgmr_rtol0.0001", "2")]):
    print("FAIL: rows", [(r["label"], r["seed"]) for r in rows]); bad = 1
for r in rows:
    if r["status"] != "ok":
        print("FAIL:", r["label"], r["seed"], r["status"]); bad = 1
    s = float(r["js_bits_reference_spread"])
    if not 0 <= s <= 1:
        print("FAIL: spread", s); bad = 1
    if r["label"] != "reference" and not 0 <= float(r["js_bits_to_reference"]) <= 1:
        print("FAIL: distance", r["js_bits_to_reference"]); bad = 1
sys.exit(bad)
PY
out=$("$FETALSIM" study integrators "$SCENARIO" --out "$tmp/b" --statistics --seeds 1,x 2>&1 >/dev/null)
rc=$?
if [ "$rc" -ne 2 ] || ! grep -q "'run.seed'" <<<"$out"; then echo "FAIL bad_seed: exit $rc ($out)"; fail=1; else echo "ok   bad_seed: $out"; fi
exit $fail
