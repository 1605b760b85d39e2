#!/usr/bin/env bash
# The alive fetus's scenarios (issue 18, item 6): scenarios/fetus_alive_tpd.toml and
# fetus_alive_uniform.toml differ in the tactile layout only. With learning frozen and both
# tactile gains at 0, touch reaches nothing, and the two fetuses move identically, bit for bit
# (q, u, the muscles' and the circuit's states, the solver's step count). With M10's gains
# (the scenarios' own) the two must differ once touch has passed its delays (D_alpha 10 ms), so
# that the test can fail. Short runs: 0.1 s and 0.03 s (the full-size circuit, 3,366 states).
#
# The start at rest (issue 18, item 4): in the deaf runs' first 0.1 s no joint turns faster than
# 2 rad/s and the mean activation stays within 5 % of its start. The bound, at the scenarios'
# tone (I_tonic 1.3) on their 0.1 N·m/rad joints: the shoulder girdles and upper arms jump to
# 1.06 rad/s within the first millisecond under the torque the balance leaves at this tone
# (0.0033 N·m, 96 muscles at a length bound; `info`), then slow to 0.07 rad/s by 100 ms: no
# growth (at I_tonic 1.4, 0.019 N·m: 1.48 rad/s, the hands ringing in their springs). On free
# joints the start snaps (38 rad/s at 50 ms at 1.4); M10's tone on its own joints (the
# _m10_tone scenarios) stays under 0.22.
set -eu
FETALSIM="$1"; ROOT="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for l in tpd uniform; do
  "$FETALSIM" run "$ROOT/scenarios/fetus_alive_$l.toml" --out "$tmp/deaf_$l" --duration 0.1 --quiet \
    --set learning.enabled=false --set neuro.g_alpha=0 --set neuro.g_no=0 \
    --set output.q.rate=1000 --set output.u.rate=1000 --set output.muscles.rate=1000 --set output.circuit.rate=1000 \
    > "$tmp/deaf_$l.log"
  "$FETALSIM" run "$ROOT/scenarios/fetus_alive_$l.toml" --out "$tmp/touch_$l" --duration 0.03 --quiet \
    --set output.muscles.rate=1000 > "$tmp/touch_$l.log"
done
/usr/bin/python3 - "$tmp" <<'PY'
import sys, h5py, numpy as np
d = sys.argv[1]
f = lambda run, l: h5py.File(f"{d}/{run}_{l}/results.h5", "r")
a, b = f("deaf", "tpd"), f("deaf", "uniform")
for g in ("q", "u", "muscles", "circuit"):
    x, y = a[g]["data"][()], b[g]["data"][()]
    assert x.shape == y.shape and x.shape[0] >= 30, (g, x.shape, y.shape)
    assert np.array_equal(x, y), f"deaf: {g} differs between the layouts"
assert np.abs(a["u"]["data"][()]).max() > 0, "the fetus does not move"
speed = np.abs(a["u"]["data"][()]).max()
assert speed < 2.0, f"not at rest: a joint turns at {speed:.3g} rad/s within 0.1 s"
cols = [c.decode() if isinstance(c, bytes) else c for c in a["muscles"].attrs["columns"]]
act = a["muscles"]["data"][()][:, [i for i, c in enumerate(cols) if c.endswith(".activation")]]
drift = np.abs(act.mean(axis=1) / act[0].mean() - 1).max()
assert act.shape[1] == 198 and drift < 0.05, f"the tone drifts by {drift:.3g} of its start"
# The muscles' groups for the reports (model/muscles: an index into its labels), MODEL.md §4.5's counts.
table = a["model/muscles"]
tcols = [c.decode() if isinstance(c, bytes) else c for c in table.attrs["columns"]]
names = [c.decode() if isinstance(c, bytes) else c for c in table.attrs["labels"]]
counts = dict(zip(names, np.bincount(table[()][:, tcols.index("group")].astype(int))))
expected = dict(neck=22, trunk=18, shoulder_girdle=20, glenohumeral=24, elbow_forearm=22, wrist=12, hip=40, knee=18, ankle=22)
assert counts == expected, counts
s, t = f("touch", "tpd"), f("touch", "uniform")
x, y = s["muscles"]["data"][()], t["muscles"]["data"][()]
assert x.shape != y.shape or not np.array_equal(x, y), "with touch the layouts moved identically (the test cannot fail)"
print("deaf: identical for the two layouts (largest speed %.3g rad/s or m/s, tone drift %.3g); with M10's gains: muscles differ by up to %.3g"
      % (speed, drift, np.max(np.abs(x - y))))
PY
# The regime map's measures per window of one run (tools/fetal_regime_map.py --windows): two
# windows of 0.05 s, and a window of 0 s refused with exit 2.
rows=$(/usr/bin/python3 "$ROOT/tools/fetal_regime_map.py" "$tmp/deaf_tpd" --windows 0.05 --skip 0 | grep -c '^| 0')
[ "$rows" -eq 2 ] || { echo "FAIL: fetal_regime_map.py --windows 0.05 printed $rows windows, not 2"; exit 1; }
rc=0; /usr/bin/python3 "$ROOT/tools/fetal_regime_map.py" "$tmp/deaf_tpd" --windows 0 > /dev/null 2>&1 || rc=$?
[ "$rc" -eq 2 ] || { echo "FAIL: fetal_regime_map.py --windows 0 exited $rc, not 2"; exit 1; }
"$FETALSIM" analyze "$tmp/deaf_tpd" > /dev/null
for fig in posture.png tactile.png movement.png; do
  [ -s "$tmp/deaf_tpd/analysis/$fig" ] || { echo "FAIL: analyze did not write $fig"; exit 1; }
done
[ "$(grep '^solver:' "$tmp/deaf_tpd.log" | cut -d, -f1-2)" = "$(grep '^solver:' "$tmp/deaf_uniform.log" | cut -d, -f1-2)" ] \
  || { echo "FAIL: the step counts differ"; grep '^solver:' "$tmp"/deaf_*.log; exit 1; }
# At full size (198 × 1542 weights learning, spindles and skin sensors between steps), a run that
# exits abruptly after its second checkpoint and is resumed equals the uninterrupted run.
kr=(--duration 0.2 --quiet --set output.checkpoint_interval=0.05 --set learning.interval=0.01
    --set output.circuit_params.rate=20 --set output.muscles.rate=200)
"$FETALSIM" run "$ROOT/scenarios/fetus_alive_tpd.toml" --out "$tmp/kr_full" "${kr[@]}" > /dev/null
set +e
"$FETALSIM" run "$ROOT/scenarios/fetus_alive_tpd.toml" --out "$tmp/kr_cut" "${kr[@]}" --abort-after-checkpoint 2 > /dev/null 2>&1
rc=$?
set -e
[ "$rc" -eq 137 ] || { echo "FAIL: the aborted run exited $rc, not 137"; exit 1; }
"$FETALSIM" resume "$tmp/kr_cut" --quiet > /dev/null
/usr/bin/python3 "$ROOT/tests/tools/h5compare.py" "$tmp/kr_full/results.h5" "$tmp/kr_cut/results.h5"
/usr/bin/python3 - "$tmp/kr_full/results.h5" <<'PY'
import sys, h5py, numpy as np
with h5py.File(sys.argv[1], "r") as f:
    W = f["circuit_params/W_alpha"]
    assert W.shape == (5, 198, 1542) and W.compression == "gzip", (W.shape, W.compression)
    assert not np.array_equal(W[0], W[-1]), "the weights did not learn"
PY
echo "PASS"
