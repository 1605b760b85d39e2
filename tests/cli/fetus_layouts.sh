#!/usr/bin/env bash
# Sensing does not change physics (issue 9): the TPD (1542 points) and uniform (448 points)
# fetuses, with the same scripted torques and the sensors integrated between steps, move
# identically, bit for bit (q, u, sites, energy, contact forces and the solver's step count),
# while their tactile outputs differ. With the sensors in CVODE's vector (skin.sensors =
# solver) the two runs must differ, so that this test can fail.
set -eu
FETALSIM="$1"; ROOT="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for mode in between_steps solver; do
  for l in tpd uniform; do
    # Contact begins at about 0.5 s (the scripted torques start); the solver-mode runs need
    # only show that they differ.
    dur=0.8; [ "$mode" = solver ] && dur=0.2
    "$FETALSIM" run "$ROOT/scenarios/fetus_$l.toml" --out "$tmp/${mode}_$l" --duration $dur \
      --set skin.sensors=$mode --set output.touch_regions.rate=100 --quiet > "$tmp/${mode}_$l.log"
  done
done
# The passive fetus has no circuit: its model line names none of the circuit's settings.
model=$(grep '^model:' "$tmp/between_steps_tpd.log")
case "$model" in
  *" 0 muscles"*) ;;
  *) echo "FAIL: the passive fetus's model line: $model"; exit 1 ;;
esac
case "$model" in
  *I_tonic*|*G_alpha*|*learning*) echo "FAIL: the passive fetus's model line names a circuit: $model"; exit 1 ;;
esac
/usr/bin/python3 - "$tmp" <<'PY'
import sys, h5py, numpy as np
d = sys.argv[1]
def load(mode, l):
    return h5py.File(f"{d}/{mode}_{l}/results.h5", "r")
a, b = load("between_steps", "tpd"), load("between_steps", "uniform")
for g in ("q", "u", "sites", "energy", "contact"):
    x, y = a[g]["data"][()], b[g]["data"][()]
    assert x.shape == y.shape and np.array_equal(x, y), f"between_steps: {g} differs between the layouts"
assert a["contact"]["data"][()][:, :2].max() > 0, "no wall or self-contact in the run"
assert a["touch_regions"]["data"].shape[1] != b["touch_regions"]["data"].shape[1] or \
    not np.array_equal(a["touch_regions"]["data"][()], b["touch_regions"]["data"][()]), "the sensors do not differ"
s, t = load("solver", "tpd"), load("solver", "uniform")
x, y = s["q"]["data"][()], t["q"]["data"][()]
assert x.shape != y.shape or not np.array_equal(x, y), "solver mode: the layouts moved identically (the test cannot fail)"
print("between_steps: identical physics for the two layouts; solver: max |dq| = %g" % np.max(np.abs(x - y)))
PY
for l in tpd uniform; do
  a=$(grep '^solver:' "$tmp/between_steps_$l.log" | cut -d, -f1-2)
  echo "$l: $a"
done
[ "$(grep '^solver:' "$tmp/between_steps_tpd.log" | cut -d, -f1-2)" = "$(grep '^solver:' "$tmp/between_steps_uniform.log" | cut -d, -f1-2)" ] \
  || { echo "FAIL: the step counts differ"; exit 1; }
echo "PASS"
