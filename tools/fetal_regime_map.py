#!/usr/bin/python3
"""Regime map of the alive fetus from the runs of tools/fetal_regime_map.sh.

usage: fetal_regime_map.py OUT [--skip 1.0] [--min-t T] [--csv FILE] [--png FILE]
       fetal_regime_map.py RUN [--skip 1.0]     (one run folder: its measures, one per line)
       fetal_regime_map.py RUN --windows W      (one run folder: its measures per window of W s,
                                                 from --skip on, as a Markdown table)

For each run OUT/it<I>_m2a<on|off>_g<G_alpha>_s<seed>/ (complete or not: what it has written),
after the first SKIP seconds:
  osc_fraction    share of (oscillator, 2 s window) pairs in which y_NO = clip(0.25 v + 0.34)
                  swings by more than 0.05 (5 % of its range)
  mean_y_no       mean oscillator output
  mean_act        mean muscle activation; sat_fraction: share of (muscle, sample) with a > 0.5
  exc_<limb>      largest rotation of the limb's joints away from their initial orientation
                  (deg; ball joints: the quaternion's angle, hinges: the angle), arm_l, arm_r,
                  leg_l, leg_r (shoulder, elbow, wrist / hip, knee, ankle)
  speed_<limb>    mean |angular velocity| of the limb's distal segment (hand, foot), rad/s
  jerk_<limb>     mean of the 1 s windows' jerk index of the limb's end site, m/s^3
  wall_fraction   share of contact samples touching the wall; self_fraction: share with a
                  self-contact force
  hfc_fraction    mean over both hands of the share of time touching the face; hfc_events: HFC
                  events (contacts longer than 1 s, M12) over both hands and all windows
  t_end           simulated time the run reached
Runs that have not reached --min-t simulated seconds (default 0: every run) are left out.
Pools the seeds of a cell (their mean) and classifies each cell:
  saturated    sat_fraction > 0.5 (half the muscles above half activation: co-contraction)
  oscillating  osc_fraction >= 0.1 (the circuit moves the body)
  quiescent    otherwise (the oscillators silent); "quiescent, drifting" if a limb still
               turns more than 5 deg from the initial posture (the body settling under its
               resting tone, touch and the fluid)
Writes the per-run table (--csv, default OUT/fetal_regime_map.csv) and the figure (--png,
default OUT/fetal_regime_map.png), and prints the per-cell table as Markdown.
"""
import argparse
import csv
import glob
import os
import re

import h5py
import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

LIMBS = {
    "arm_l": ["upper_arm_left", "forearm_left", "hand_left"],
    "arm_r": ["upper_arm_right", "forearm_right", "hand_right"],
    "leg_l": ["thigh_left", "shank_left", "foot_left"],
    "leg_r": ["thigh_right", "shank_right", "foot_right"],
}
SITES = {"arm_l": "hand_left_end", "arm_r": "hand_right_end", "leg_l": "foot_left_end", "leg_r": "foot_right_end"}
NAME = re.compile(r"it([0-9.]+)_m2a(on|off)_g([0-9.]+)_s([0-9]+)$")


def cols(g):
    return [c.decode() if isinstance(c, bytes) else str(c) for c in g.attrs["columns"]]


def group(f, name, skip, until=float("inf")):
    t = f[name + "/time"][()]
    d = f[name + "/data"][()]
    keep = (t >= skip) & (t < until)
    return t[keep], d[keep], cols(f[name])


def excursion_deg(q, c, seg, q0=None):
    """Largest rotation of segment seg's joint from q0 (default: its first sample; deg)."""
    q0 = q[0] if q0 is None else q0
    if seg + ".qw" in c:
        i = [c.index(seg + k) for k in (".qw", ".qx", ".qy", ".qz")]
        Q, Q0 = q[:, i], q0[i]
        dots = np.clip(np.abs(Q @ Q0) / (np.linalg.norm(Q, axis=1) * np.linalg.norm(Q0)), 0, 1)
        return np.degrees(2 * np.arccos(dots)).max()
    angles = [k for k, name in enumerate(c) if name.startswith(seg + ".")]
    if not angles:
        return 0.0
    return np.degrees(np.abs(q[:, angles] - q0[angles]).max())


def measure(run, skip, until=float("inf")):
    """The measures over [skip, until) (the excursions from the initial posture, t = 0). With
    `until` given, the window reducers' rows (stamped at their windows' ends) are those of the
    windows inside (skip, until]."""
    windows = (skip, until) if until == float("inf") else (skip + 1e-9, until + 1e-9)
    r = {}
    with h5py.File(os.path.join(run, "results.h5"), "r") as f:
        t, C, cc = group(f, "circuit", skip, until)
        r["t_end"] = float(f["q/time"][()][-1]) if f["q/time"].shape[0] else 0.0
        if len(t) < 2:
            return None
        v = C[:, [k for k, n in enumerate(cc) if n.endswith(".no_v")]]
        y = np.clip(0.25 * v + 0.34, 0, 1)
        r["mean_y_no"] = y.mean()
        win = max(1, int(round(2.0 / np.median(np.diff(t)))))
        swings = [np.ptp(y[k:k + win], axis=0) > 0.05 for k in range(0, len(t) - win + 1, win)]
        r["osc_fraction"] = float(np.mean(swings)) if swings else float("nan")
        _, M, mc = group(f, "muscles", skip, until)
        a = M[:, [k for k, n in enumerate(mc) if n.endswith(".activation")]]
        r["mean_act"], r["sat_fraction"] = a.mean(), (a > 0.5).mean()
        _, q_all, qc = group(f, "q", 0.0)
        _, q, _ = group(f, "q", 0.0 if until == float("inf") else skip, until)
        _, u, uc = group(f, "u", skip, until)
        for limb, segs in LIMBS.items():
            r["exc_" + limb] = max(excursion_deg(q, qc, s, q_all[0]) for s in segs)
            w = [k for k, n in enumerate(uc) if n.startswith(segs[-1] + ".")]
            r["speed_" + limb] = float(np.abs(u[:, w]).max(axis=1).mean()) if w else float("nan")
        _, J, jc = group(f, "jerk_windows", *windows)
        for limb, site in SITES.items():
            k = jc.index(site + ".jerk_mean")
            r["jerk_" + limb] = float(J[:, k].mean()) if len(J) else float("nan")
        _, K, kc = group(f, "contact", skip, until)
        r["wall_fraction"] = float((K[:, kc.index("wall_contact")] > 0).mean())
        r["self_fraction"] = float((K[:, kc.index("self_force")] > 0).mean())
        r["hfc_fraction"] = float(np.mean([(K[:, kc.index(h)] > 0).mean() for h in ("hfc_hand_left", "hfc_hand_right")]))
        _, W, wc = group(f, "contact_windows", *((0.0, until) if until == float("inf") else windows))
        r["hfc_events"] = float(W[:, [wc.index("hfc_hand_left_events"), wc.index("hfc_hand_right_events")]].sum()) if len(W) else 0.0
    return r


def classify(c):
    if c["sat_fraction"] > 0.5:
        return "saturated"
    if c["osc_fraction"] >= 0.1:
        return "oscillating"
    return "quiescent, drifting" if max(c["exc_" + l] for l in LIMBS) > 5.0 else "quiescent"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--skip", type=float, default=1.0)
    ap.add_argument("--min-t", type=float, default=0.0)
    ap.add_argument("--csv")
    ap.add_argument("--png")
    ap.add_argument("--windows", type=float, help="one run: its measures per window of this many seconds")
    args = ap.parse_args()
    if args.windows is not None and not args.windows > 0:
        ap.error(f"--windows {args.windows:g}: a window must be longer than 0 s")
    if args.windows and os.path.exists(os.path.join(args.out, "results.h5")):
        with h5py.File(os.path.join(args.out, "results.h5"), "r") as f:
            t_end = float(f["q/time"][()][-1])
        print("| window (s) | oscillating | mean a | saturated | excursion arms, legs (deg) | jerk hands (m/s³) | wall | HFC | HFC events |")
        print("|---|---|---|---|---|---|---|---|---|")
        lo = args.skip
        while lo < t_end - 1e-9:
            hi = min(lo + args.windows, t_end + 1e-9)
            r = measure(args.out, lo, hi)
            if r is None:
                raise SystemExit(f"fetal_regime_map.py: {args.out}: the window {lo:g}-{hi:g} s has fewer than 2 circuit samples")
            arms = max(r["exc_arm_l"], r["exc_arm_r"])
            legs = max(r["exc_leg_l"], r["exc_leg_r"])
            print(f"| {lo:g}-{min(hi, t_end):g} | {r['osc_fraction']:.2f} | {r['mean_act']:.3f} | {r['sat_fraction']:.2f} | "
                  f"{arms:.1f}, {legs:.1f} | {r['jerk_arm_l']:.3g}, {r['jerk_arm_r']:.3g} | {r['wall_fraction']:.2f} | "
                  f"{r['hfc_fraction']:.3f} | {r['hfc_events']:g} |")
            lo = hi
        return
    if os.path.exists(os.path.join(args.out, "results.h5")):
        r = measure(args.out, args.skip)
        if r is None:
            raise SystemExit(f"fetal_regime_map.py: {args.out} has no circuit samples after {args.skip:g} s")
        for k, v in r.items():
            print(f"{k} = {v:.6g}")
        print(f"class = {classify(r)}")
        return
    rows = []
    for run in sorted(glob.glob(os.path.join(args.out, "it*_m2a*_g*_s*"))):
        m = NAME.search(run)
        if not m or not os.path.isdir(run) or not os.path.exists(os.path.join(run, "results.h5")):
            continue
        r = measure(run, args.skip)
        if r is None or r["t_end"] < args.min_t - 1e-9:
            continue
        r.update(i_tonic=float(m.group(1)), m2a=m.group(2), g_alpha=float(m.group(3)), seed=int(m.group(4)))
        rows.append(r)
    if not rows:
        raise SystemExit(f"fetal_regime_map.py: no runs with data in {args.out}")
    keys = ["i_tonic", "m2a", "g_alpha", "seed", "t_end"] + [k for k in rows[0] if k not in ("i_tonic", "m2a", "g_alpha", "seed", "t_end")]
    with open(args.csv or os.path.join(args.out, "fetal_regime_map.csv"), "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(keys)
        for r in rows:
            w.writerow([r[k] if isinstance(r[k], str) else f"{r[k]:.6g}" for k in keys])
    cells = {}
    for r in rows:
        cells.setdefault((r["i_tonic"], r["m2a"], r["g_alpha"]), []).append(r)
    print("| I_tonic | muscle→α | G_α, G_NO | seeds (s) | oscillating | mean a | saturated | excursion arms, legs (deg) | hand speed (rad/s) | jerk hands (m/s³) | wall | self | HFC | class |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    pooled = {}
    for key in sorted(cells):
        rs = cells[key]
        c = {k: float(np.mean([r[k] for r in rs])) for k in keys if k not in ("m2a", "seed")}
        pooled[key] = c
        arms = np.mean([c["exc_arm_l"], c["exc_arm_r"]])
        legs = np.mean([c["exc_leg_l"], c["exc_leg_r"]])
        print(f"| {key[0]:g} | {key[1]} | {key[2]:g}, {key[2] / 2:g} | {len(rs)} ({min(r['t_end'] for r in rs):.1f}) | "
              f"{c['osc_fraction']:.2f} | {c['mean_act']:.3f} | {c['sat_fraction']:.2f} | {arms:.1f}, {legs:.1f} | "
              f"{np.mean([c['speed_arm_l'], c['speed_arm_r']]):.2f} | {np.mean([c['jerk_arm_l'], c['jerk_arm_r']]):.3g} | "
              f"{c['wall_fraction']:.2f} | {c['self_fraction']:.2f} | {c['hfc_fraction']:.3f} | {classify(c)} |")
    fig, axes = plt.subplots(2, 3, figsize=(13, 7), sharex=True)
    panels = [("osc_fraction", "oscillating fraction"), ("mean_act", "mean activation"),
              ("exc_arm_r", "right arm excursion (deg)"), ("speed_arm_r", "right hand speed (rad/s)"),
              ("wall_fraction", "wall contact fraction"), ("jerk_arm_r", "right hand jerk (m/s³)")]
    for ax, (k, label) in zip(axes.flat, panels):
        for m2a, style in (("on", "-"), ("off", "--")):
            for g, colour in ((0.02, "tab:blue"), (0.04, "tab:orange"), (0.06, "tab:green")):
                pts = sorted((key[0], pooled[key][k]) for key in pooled if key[1] == m2a and key[2] == g)
                if pts:
                    ax.plot(*zip(*pts), style, marker="o", color=colour, label=f"muscle→α {m2a}, G_α {g:g}")
        ax.set_title(label)
        ax.set_xlabel("I_tonic")
        if k.startswith("jerk"):
            ax.set_yscale("log")
    axes.flat[0].legend(fontsize=7)
    fig.suptitle(f"Alive fetus regime map (after the first {args.skip:g} s)")
    fig.tight_layout()
    fig.savefig(args.png or os.path.join(args.out, "fetal_regime_map.png"), dpi=110)


if __name__ == "__main__":
    main()
