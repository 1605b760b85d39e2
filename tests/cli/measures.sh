#!/usr/bin/env bash
# The test actuator and the measures (issue 9) on a small body (tests/data/measures.toml): a
# scripted push holds the arm against the wall for about 2 s, then short pulses tap it.
# (1) Each window reducer equals an offline computation from the fine series stored beside
#     it at the same rate (contact at 1 kHz -> contact_windows; segment_forces at 100 Hz ->
#     segment_forces_windows; touch at 100 Hz -> touch_windows, and the per-region means and
#     maxima of touch_regions from touch's per-point samples at its times; sites at 1 kHz ->
#     jerk_windows, the jerk index): means to 1e-12 relative (the same sums, in the same order, so
#     in practice exactly), maxima and event counts exactly; the run has wall contact, one
#     event longer than 1 s and taps shorter than 1 s.
# (2) A run interrupted after a checkpoint that falls inside a window and inside a contact
#     run, and resumed, equals the uninterrupted run (strict comparison).
# (3) `fetalsim info` prints the per-segment table and the sampling cost; bad torque keys
#     exit 2 naming the key; `fetalsim analyze` draws the body's figures.
set -eu
FETALSIM="$1"; SRC="$2"
SCEN="$SRC/tests/data/measures.toml"
H5COMPARE=(/usr/bin/python3 "$SRC/tests/tools/h5compare.py")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$FETALSIM" run "$SCEN" --out "$tmp/full" --quiet > /dev/null

/usr/bin/python3 - "$tmp/full/results.h5" <<'PY'
import math, sys
import h5py
import numpy as np

f = h5py.File(sys.argv[1], "r")
def cols(g):
    return [c.decode() if isinstance(c, bytes) else str(c) for c in g.attrs["columns"]]

def offline(fine, fine_t, rate, window, spec):
    """(op "jerk": the mean over the window of ‖a_k − a_(k−1)‖·rate, a = columns c..c+2.)"""
    """spec: list of (op, column, min_duration). Windows [w·W, (w+1)·W) of the samples, emitted
    when a later window has a sample; events: runs of samples > 0.5 longer than min_duration
    (n / rate > D), counted at the sample that makes them one."""
    rows, times = [], []
    run = [0] * len(spec)
    prev = [None] * len(spec)
    njerk = [0] * len(spec)
    acc, count, cur = None, 0, None
    for t, r in zip(fine_t, fine):
        w = math.floor(t / window)
        if cur is not None and w != cur and count > 0:
            rows.append([a / count if op == "mean" else (a / njerk[i] if op == "jerk" else a)
                         for i, (a, (op, _, _)) in enumerate(zip(acc, spec))])
            times.append((cur + 1) * window)
            acc, count = None, 0
            njerk = [0] * len(spec)
        cur = w
        if acc is None:
            acc = [0.0] * len(spec)
        for i, (op, c, d) in enumerate(spec):
            v = r[c]
            if op == "mean":
                acc[i] += v
            elif op == "max":
                acc[i] = v if count == 0 else max(acc[i], v)
            elif op == "jerk":
                a = r[c : c + 3]
                if prev[i] is not None:
                    dx, dy, dz = a[0] - prev[i][0], a[1] - prev[i][1], a[2] - prev[i][2]
                    acc[i] += math.sqrt(dx * dx + dy * dy + dz * dz) * rate
                    njerk[i] += 1
                prev[i] = a.copy()
            else:
                run[i] = run[i] + 1 if v > 0.5 else 0
                if run[i] == math.floor(d * rate) + 1:
                    acc[i] += 1.0
        count += 1
    return np.array(times), np.array(rows)

def check(fine_name, red_name, spec_of):
    fine_g, red_g = f[fine_name], f[red_name]
    assert fine_g.attrs["rate_hz"] == red_g.attrs["rate_hz"], "the test stores the fine series at the grid's rate"
    rate, window = red_g.attrs["rate_hz"], red_g.attrs["window_s"]
    fc, rc = cols(fine_g), cols(red_g)
    spec = [spec_of(c, fc) for c in rc]
    t, rows = offline(fine_g["data"][:], fine_g["time"][:], rate, window, spec)
    got_t, got = red_g["time"][:], red_g["data"][:]
    assert got.shape == rows.shape, (red_name, got.shape, rows.shape)
    assert np.array_equal(got_t, t), (red_name, got_t, t)
    for i, (op, _, _) in enumerate(spec):
        if op in ("mean", "jerk"):
            err = np.max(np.abs(got[:, i] - rows[:, i]) / np.maximum(np.abs(rows[:, i]), 1e-300))
            assert err <= 1e-12, (red_name, rc[i], err)
        else:
            assert np.array_equal(got[:, i], rows[:, i]), (red_name, rc[i], got[:, i], rows[:, i])
    return rc, got

def contact_spec(name, fc):
    for suffix, op in (("_mean", "mean"), ("_max", "max"), ("_fraction", "mean"), ("_events", "events")):
        if name.endswith(suffix):
            return (op, fc.index(name[: -len(suffix)]), 1.0)
    raise AssertionError(name)

rc, got = check("contact", "contact_windows", contact_spec)
frac, ev = got[:, rc.index("wall_contact_fraction")], got[:, rc.index("wall_contact_events")]
assert frac.max() == 1.0 and ev.sum() == 1, (frac, ev)  # the push: one event longer than 1 s
late = got[3:, :]  # the taps, from 3 s: contact, but no event
assert late[:, rc.index("wall_contact_fraction")].max() > 0 and late[:, rc.index("wall_contact_events")].sum() == 0, late
assert got[:, rc.index("wall_force_max")].max() > 0.05
# Hand-face contact columns exist (self-contact fills them; here the hand never meets the head).
assert "hfc_hand_left_fraction" in rc and "hfc_hand_left_events" in rc
rc2, _ = check("segment_forces", "segment_forces_windows",
               lambda name, fc: ("max" if name.endswith("_max") else "mean", fc.index(name.rsplit("_", 1)[0]), 0.0))
# touch (per point pressure and Merkel output, 100 Hz) -> touch_windows (per point max and mean)
rc3, got3 = check("touch", "touch_windows",
                  lambda name, fc: ("max" if name.endswith("_max") else "mean", fc.index(name.rsplit("_", 1)[0]), 0.0))
assert got3[:, : len(rc3) // 2].max() > 1.0, "the points feel the wall"
# touch_regions (10 Hz) against the per-point touch samples at the same times: per segment and
# region, the mean pressure, the mean and the largest Merkel output.
tp = f["model/tactile_points"][:]
reg = [c.decode() if isinstance(c, bytes) else str(c) for c in f["model/tactile_points"].attrs["labels"]]
seg = [c.decode() if isinstance(c, bytes) else str(c) for c in f["model/segments"].attrs["labels"]]
K = tp.shape[0]
tg, tr = f["touch"], f["touch_regions"]
t_touch, d_touch = tg["time"][:], tg["data"][:]
t_reg, d_reg, c_reg = tr["time"][:], tr["data"][:], cols(tr)
idx = np.searchsorted(t_touch, t_reg)
assert np.array_equal(t_touch[idx], t_reg)
n_regions = 0
for ci in range(0, len(c_reg), 3):
    name = c_reg[ci].rsplit(".", 1)[0]
    s_name, r_name = name.split("/")
    pts = [k for k in range(K) if seg[int(tp[k, 6])] == s_name and reg[int(tp[k, 3])] == r_name]
    assert pts, name
    P, M = d_touch[idx][:, pts], d_touch[idx][:, [K + k for k in pts]]
    assert np.allclose(d_reg[:, ci], P.sum(axis=1) / len(pts), rtol=1e-12, atol=0), name
    assert np.allclose(d_reg[:, ci + 1], M.sum(axis=1) / len(pts), rtol=1e-12, atol=0), name
    assert np.array_equal(d_reg[:, ci + 2], M.max(axis=1)), name
    n_regions += 1
assert n_regions == 3, n_regions
# sites (1 kHz) -> jerk_windows (the jerk index per site)
rc4, got4 = check("sites", "jerk_windows", lambda name, fc: ("jerk", fc.index(name.split(".")[0] + ".ax"), 0.0))
assert got4.min() > 0, got4
print(f"jerk index of the hand per 1 s window: {got4[:, 0].round(3).tolist()} m/s^3")
print(f"reducers equal the offline computation: {len(rc)} + {len(rc2)} columns, wall contact per window {frac.round(3).tolist()}, events {ev.tolist()}")
PY

# (1b) The measures from the steps' own evaluations (output.measures_from = "steps", the
#     default: contact and segment_forces from the corrector's last evaluation at each accepted
#     step, linear between steps; the sites' accelerations from CVODE's interpolant) against a
#     fresh sense or RHS evaluation at every sample ("samples"), for Newton-SPGMR (the
#     scenario's), fixed point and Newton-dense (which falls back to sensing at the samples:
#     its difference quotients go through the RHS itself). The trajectory is the same bit for
#     bit. Tolerances: window means of forces and the jerk index 1e-3 of the column's largest
#     value (linear interpolation over steps of about 1 ms: O(h²); measured 1.5e-5 and 1e-4),
#     maxima 2e-3 (measured 1.8e-4), contact fractions 5e-3 absolute (a contact edge inside a
#     step is interpolated, not located: at most one step per edge; measured 1.4e-3), event
#     counts exactly; the sites' accelerations 5e-3 of the largest (measured 8e-4).
for it in spgmr fixed dense; do
  case $it in
    spgmr) extra=() ;;
    fixed) extra=(--set solver.iteration=fixed_point) ;;
    dense) extra=(--set solver.linear_solver=dense) ;;
  esac
  "$FETALSIM" run "$SCEN" --out "$tmp/steps_$it" --quiet "${extra[@]}" > /dev/null
  "$FETALSIM" run "$SCEN" --out "$tmp/samples_$it" --quiet "${extra[@]}" --set output.measures_from=samples > /dev/null
  /usr/bin/python3 - "$tmp/steps_$it/results.h5" "$tmp/samples_$it/results.h5" "$it" <<'PY'
import sys
import h5py
import numpy as np
a, b, it = h5py.File(sys.argv[1], "r"), h5py.File(sys.argv[2], "r"), sys.argv[3]
for g in ("q", "u"):
    assert np.array_equal(a[g]["data"][:], b[g]["data"][:]), (it, g, "the measures changed the trajectory")
def cols(g):
    return [c.decode() if isinstance(c, bytes) else str(c) for c in a[g].attrs["columns"]]
def scaled(g):
    x, y = a[g]["data"][:], b[g]["data"][:]
    assert x.shape == y.shape, (it, g, x.shape, y.shape)
    return np.abs(x - y).max(axis=0) / np.maximum(np.abs(y).max(axis=0), 1e-300), np.abs(x - y).max(axis=0), x, y
rel, ab, x, y = scaled("contact_windows")
for i, c in enumerate(cols("contact_windows")):
    if c.endswith("_events"):
        assert np.array_equal(x[:, i], y[:, i]), (it, c, x[:, i], y[:, i])
    elif c.endswith("_fraction"):
        assert ab[i] <= 5e-3, (it, c, ab[i])
    elif c.endswith("_max"):
        assert rel[i] <= 2e-3, (it, c, rel[i])
    else:
        assert rel[i] <= 1e-3, (it, c, rel[i])
if it == "dense":
    # No recorded measures: the same samples as "samples", bit for bit.
    for g in ("contact", "contact_windows", "segment_forces", "segment_forces_windows"):
        assert np.array_equal(a[g]["data"][:], b[g]["data"][:]), (it, g)
rel, _, _, _ = scaled("segment_forces_windows")
for i, c in enumerate(cols("segment_forces_windows")):
    assert rel[i] <= (2e-3 if c.endswith("_max") else 1e-3), (it, c, rel[i])
rel, _, _, _ = scaled("jerk_windows")
assert rel.max() <= 1e-3, (it, rel)
rel, _, _, _ = scaled("sites")
acc = [i for i, c in enumerate(cols("sites")) if c.rsplit(".", 1)[1] in ("ax", "ay", "az")]
assert max(rel[i] for i in acc) <= 5e-3, (it, rel)
assert max(rel[i] for i in range(len(rel)) if i not in acc) <= 1e-12, (it, rel)
print(f"{it}: measures from the steps within tolerance of the samples' (jerk {scaled('jerk_windows')[0].max():.1e})")
PY
done

# (2) Interrupted at checkpoint 2 (t = 1.4 s: inside the 1 s window [1, 2) and inside the push's
# contact run, before it passes 1 s at about 1.44 s: a lost run length would move the event to
# the next window), resumed.
"$FETALSIM" run "$SCEN" --out "$tmp/ref" --set output.checkpoint_interval=0.7 --quiet > /dev/null
set +e
"$FETALSIM" run "$SCEN" --out "$tmp/cut" --set output.checkpoint_interval=0.7 --quiet --abort-after-checkpoint 2 > /dev/null 2>&1
rc=$?
set -e
[ "$rc" -eq 137 ] || { echo "FAIL: the aborted run exited $rc, not 137"; exit 1; }
"$FETALSIM" resume "$tmp/cut" --quiet > /dev/null
"${H5COMPARE[@]}" "$tmp/ref/results.h5" "$tmp/cut/results.h5"
echo "interrupted inside a window and a contact run, resumed: equal to the uninterrupted run"

# (3) info, bad keys, analyze.
"$FETALSIM" info "$SCEN" > "$tmp/info.txt"
for pat in "per segment:" "hand_left .*weld" "total .* 2 " "torque push: upper_arm.rate, step" \
           "contact_windows .*reduced over 1 s windows" "sampling cost per simulated second: 0 full evaluations (sites), 100 evaluations of stages 1-6" \
           "from the steps' own evaluations (output.measures_from = steps): contact, contact_windows, segment_forces, segment_forces_windows; the sites' accelerations from the integrator's interpolant" \
           "hand-face contact: 1 hands against region 'face' of 'head'"; do
  grep -q -- "$pat" "$tmp/info.txt" || { echo "FAIL: info lacks '$pat'"; cat "$tmp/info.txt"; exit 1; }
done
expect_bad() {
  local pat="$1"; shift
  set +e
  msg=$("$FETALSIM" info "$SCEN" "$@" 2>&1)
  rc=$?
  set -e
  [ "$rc" -eq 2 ] || { echo "FAIL: $* exited $rc, not 2"; exit 1; }
  echo "$msg" | grep -q -- "$pat" || { echo "FAIL: $* said: $msg"; exit 1; }
}
expect_bad "key 'torque.push.joint' = \"elbow\": no segment of that name" --set torque.push.joint=elbow
expect_bad "key 'torque.push.axis' = 1 is out of range: the joint of 'upper_arm' has 1 coordinate" --set torque.push.axis=1
expect_bad "key 'torque.x.joint' is required" --set torque.x.amplitude=0.1
expect_bad "key 'torque.push.shape' must be one of" --set torque.push.shape=square
expect_bad "torque 'push': stop = " --set torque.push.stop=0.35
expect_bad "key 'measures.head': the model has no skinned segment 'skull'" --set measures.head=skull
"$FETALSIM" analyze "$tmp/full" --times 0,1.5,4 > /dev/null
for fig in posture.png contact_map.png tactile.png contact_windows.csv; do
  [ -s "$tmp/full/analysis/$fig" ] || { echo "FAIL: analyze did not write $fig"; exit 1; }
done
# A posture time past the run's end is refused (issue 22, item 4), not drawn at the end.
set +e
"$FETALSIM" analyze "$tmp/full" --times 0,99 > /dev/null 2> "$tmp/times_err.txt"
rc=$?
set -e
[ "$rc" -eq 2 ] && grep -q -- "--times 99: the run lasts" "$tmp/times_err.txt" ||
  { echo "FAIL: --times 99 gave exit $rc"; cat "$tmp/times_err.txt"; exit 1; }
echo "info, bad torque keys, analyze: fine"
