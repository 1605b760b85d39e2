#!/usr/bin/python3
"""Summary of the M10 §IV-A experiment from the runs of tools/results_simple.sh.

usage: results_simple.py OUT FIGDIR [--from T0] [--to T1] [--bins N]

1. Direction distributions over [T0, T1] (default: the last half of the runs) for every
   run: a grid figure, FIGDIR/simple_directions.png.
2. Jensen-Shannon divergences (bits) between every pair of runs: the mean within the
   uniform runs, within the uneven runs, and between the layouts. The question of M10 Fig. 8:
   do the layouts differ by more than seeds do?
3. Reciprocal connectivity (M10 Fig. 9): for each antagonistic pair of muscles (j, j + 6, on
   opposite sides), the correlation of their W_NO rows over the 109 tactile points, at the
   first weight snapshot (t = 0, random weights) and at the last. Reciprocal (opposite-sign)
   connectivity shows as correlations going negative. Figure FIGDIR/simple_wno.png (the top
   side ring of each run at the end), and FIGDIR/simple_learning.png: the mean antagonist
   correlation and the relative weight change ‖W(t) − W_0‖ / ‖W_0‖ over time, every run.
4. Shape measures that do not depend on where the link settled (a seed's symmetry breaking
   can put it at any azimuth, and disjoint distributions saturate the JS divergence at 1 bit):
   per run the mean tilt, the circular mean and spread of the azimuth, the entropy of the
   direction histogram, and the JS divergence of tilt × azimuth histograms aligned on each
   run's circular mean azimuth.
Runs that are not complete, or (with --to) end before T1, are left out and named on stderr.
Prints a Markdown summary (tables) to stdout.
"""
import argparse
import itertools
import math
import os
import re
import sys

import h5py
import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import importlib.util

spec = importlib.util.spec_from_file_location("analyze", os.path.join(os.path.dirname(__file__), "analyze.py"))
an = importlib.util.module_from_spec(spec)
spec.loader.exec_module(an)


def weights(run):
    with h5py.File(os.path.join(run, "results.h5"), "r") as f:
        tp = f["model/tactile_points"][:]
        W_no = an.weight_matrix(f, "W_no")
        t = f["circuit_params/time"][:]
    return t, W_no, tp


def directions(run, t0, t1):
    """Tilt (deg) and azimuth (rad) of the upper link's axis over [t0, t1]."""
    with h5py.File(os.path.join(run, "results.h5"), "r") as f:
        t = f["q/time"][:]
        q = f["q/data"][:]
    a = an.link_axis(q[(t >= t0) & (t <= t1)])
    return np.degrees(np.arccos(np.clip(a[:, 2], -1, 1))), np.arctan2(a[:, 1], a[:, 0])


def circular(az):
    """Circular mean (deg, 0-360) and circular standard deviation (deg) of angles in rad."""
    c, s = np.cos(az).mean(), np.sin(az).mean()
    r = min(math.hypot(c, s), 1.0)
    return math.degrees(math.atan2(s, c)) % 360, math.degrees(math.sqrt(-2 * math.log(max(r, 1e-300))))


def aligned_histogram(tilt, az, mean_deg, tilt_bins=12, az_bins=36):
    rel = (np.degrees(az) - mean_deg + 180) % 360 - 180
    h, _, _ = np.histogram2d(tilt, rel, bins=[np.linspace(0, 36, tilt_bins + 1), np.linspace(-180, 180, az_bins + 1)])
    return h / max(h.sum(), 1)


def entropy_bits(h):
    p = h.ravel()
    p = p[p > 0]
    return float(-np.sum(p * np.log2(p)))


def axis_distance(az_deg):
    """Angle (deg, 0-90) from an azimuth to the nearest of 0° and 180°: the uneven layout's
    patch axis (docs/tactile_layouts.md). For a uniformly random azimuth its mean is 45°."""
    d = az_deg % 180
    return min(d, 180 - d)


def pair_corr(W, k):
    """Mean correlation of the W_NO rows of muscles j and j + k (k·30° apart), over j."""
    n = W.shape[0]
    return float(np.mean([np.corrcoef(W[j], W[(j + k) % n])[0, 1] for j in range(n)]))


def antagonist_corr(W):
    n = W.shape[0]
    return np.array([np.corrcoef(W[j], W[(j + n // 2) % n])[0, 1] for j in range(n // 2)])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out")
    ap.add_argument("figdir")
    ap.add_argument("--from", dest="t0", type=float, default=None)
    ap.add_argument("--to", dest="t1", type=float, default=None)
    ap.add_argument("--bins", type=int, default=24)
    a = ap.parse_args()
    runs = sorted(d for d in os.listdir(a.out) if re.match(r"(uniform|uneven)-seed\d+$", d)
                  and os.path.exists(os.path.join(a.out, d, "status.toml"))
                  and 'status = "complete"' in open(os.path.join(a.out, d, "status.toml")).read())
    if a.t1 is not None:
        short = []
        for r in runs:
            with h5py.File(os.path.join(a.out, r, "results.h5"), "r") as f:
                if f["q/time"][-1] < a.t1 - 1e-6:
                    short.append(r)
        runs = [r for r in runs if r not in short]
        if short:
            print(f"results_simple: left out (ending before {a.t1:g} s): {', '.join(short)}", file=sys.stderr)
    if not runs:
        raise SystemExit("results_simple: no complete runs")
    os.makedirs(a.figdir, exist_ok=True)
    hist = {}
    for r in runs:
        with h5py.File(os.path.join(a.out, r, "results.h5"), "r") as f:
            end = f["q/time"][-1]
        t0 = a.t0 if a.t0 is not None else end / 2
        t1 = a.t1 if a.t1 is not None else end
        hist[r] = an.direction_histogram(os.path.join(a.out, r), t0, t1, a.bins)
    # 1. Direction grid.
    layouts = ["uniform", "uneven"]
    seeds = sorted({int(r.split("seed")[1]) for r in runs})
    fig, axs = plt.subplots(2, len(seeds), figsize=(3.2 * len(seeds), 6.2), squeeze=False)
    for i, lay in enumerate(layouts):
        for k, s in enumerate(seeds):
            ax = axs[i, k]
            r = f"{lay}-seed{s}"
            ax.axis("off")
            if r not in hist:
                continue
            h, edges, t0, t1, _ = hist[r]
            ax.imshow(h.T, origin="lower", extent=[edges[0], edges[-1], edges[0], edges[-1]], cmap="magma")
            ax.add_patch(plt.Circle((0, 0), 0.5, fill=False, color="w", lw=0.6, ls="--"))
            ax.set_title(f"{r}\n{t0:g}-{t1:g} s", fontsize=8)
    fig.suptitle("upper link direction seen from the top (M10 Fig. 8)", fontsize=10)
    fig.tight_layout()
    fig.savefig(os.path.join(a.figdir, "simple_directions.png"), dpi=110)
    plt.close(fig)
    # 2. Jensen-Shannon divergences.
    within = {lay: [] for lay in layouts}
    between, paired = [], []
    for r1, r2 in itertools.combinations(runs, 2):
        d = an.js_divergence(hist[r1][0], hist[r2][0])
        l1, l2 = r1.split("-")[0], r2.split("-")[0]
        (within[l1] if l1 == l2 else between).append(d)
        if l1 != l2 and r1.split("seed")[1] == r2.split("seed")[1]:
            paired.append(d)  # same seed: same initial weights and oscillator states
    print("| pairs | n | mean JS [bits] | range |")
    print("|---|---|---|---|")
    for name, v in [("within uniform", within["uniform"]), ("within uneven", within["uneven"]),
                    ("uniform vs uneven", between), ("uniform vs uneven, same seed", paired)]:
        if v:
            print(f"| {name} | {len(v)} | {np.mean(v):.3f} | {min(v):.3f}-{max(v):.3f} |")
    # 2b. Shape measures, independent of where the link settled.
    shape, aligned = {}, {}
    for r in runs:
        _, _, t0, t1, _ = hist[r]
        tilt, az = directions(os.path.join(a.out, r), t0, t1)
        mean_az, spread = circular(az)
        shape[r] = (tilt.mean(), mean_az, spread, entropy_bits(hist[r][0]))
        aligned[r] = aligned_histogram(tilt, az, mean_az)
    print()
    print("| run | mean tilt [deg] | azimuth: circular mean [deg] | from the patch axis (0°/180°) [deg] | circular spread [deg] | entropy of the direction histogram [bits] |")
    print("|---|---|---|---|---|---|")
    for r in runs:
        print(f"| {r} | {shape[r][0]:.1f} | {shape[r][1]:.0f} | {axis_distance(shape[r][1]):.0f} | {shape[r][2]:.1f} | {shape[r][3]:.2f} |")
    print()
    print("| layout | n | from the patch axis [deg], mean ± sd | circular spread [deg], mean ± sd | entropy [bits], mean ± sd |")
    print("|---|---|---|---|---|")
    for lay in layouts:
        v = [shape[r] for r in runs if r.startswith(lay)]
        if v:
            ax_d = np.array([axis_distance(x[1]) for x in v])
            sp, en = np.array([x[2] for x in v]), np.array([x[3] for x in v])
            sd = (lambda x: x.std(ddof=1) if len(x) > 1 else 0.0)
            print(f"| {lay} | {len(v)} | {ax_d.mean():.0f} ± {sd(ax_d):.0f} | {sp.mean():.1f} ± {sd(sp):.1f} "
                  f"| {en.mean():.2f} ± {sd(en):.2f} |")
    within_a = {lay: [] for lay in layouts}
    between_a = []
    for r1, r2 in itertools.combinations(runs, 2):
        d = an.js_divergence(aligned[r1], aligned[r2])
        l1, l2 = r1.split("-")[0], r2.split("-")[0]
        (within_a[l1] if l1 == l2 else between_a).append(d)
    print()
    print("| pairs (aligned on each run's mean azimuth) | n | mean JS [bits] | range |")
    print("|---|---|---|---|")
    for name, v in [("within uniform", within_a["uniform"]), ("within uneven", within_a["uneven"]),
                    ("uniform vs uneven", between_a)]:
        if v:
            print(f"| {name} | {len(v)} | {np.mean(v):.3f} | {min(v):.3f}-{max(v):.3f} |")
    # 3. Reciprocal connectivity.
    print()
    print("| run | t of last weights [s] | ‖W_end − W_0‖ / ‖W_0‖ | antagonist W_NO row correlation at t = 0 (mean, min) | at the end (mean, min) |")
    print("|---|---|---|---|---|")
    # Specificity: antagonists (180° apart) against neighbours (30°) and orthogonal pairs (90°).
    spec_rows = []
    fig, axs = plt.subplots(2, len(seeds), figsize=(3.4 * len(seeds), 6.4), squeeze=False)
    for r in runs:
        t, W, tp = weights(os.path.join(a.out, r))
        spec_rows.append((r, [pair_corr(W[0], k) for k in (1, 3, 6)], [pair_corr(W[-1], k) for k in (1, 3, 6)]))
        c0, c1 = antagonist_corr(W[0]), antagonist_corr(W[-1])
        change = np.linalg.norm(W[-1] - W[0]) / np.linalg.norm(W[0])
        print(f"| {r} | {t[-1]:g} | {change:.3f} | {c0.mean():+.3f}, {c0.min():+.3f} | {c1.mean():+.3f}, {c1.min():+.3f} |")
        top = int(tp[tp[:, 3] == 0, 4].max())
        idx = np.where((tp[:, 3] == 0) & (tp[:, 4] == top))[0]
        az = np.degrees(np.arctan2(tp[idx, 1], tp[idx, 0])) % 360
        idx = idx[np.argsort(az)]
        lay, s = r.split("-seed")
        ax = axs[layouts.index(lay), seeds.index(int(s))]
        M = W[-1][:, idx]
        vmax = np.max(np.abs(M)) or 1
        ax.imshow(M, cmap="RdBu_r", vmin=-vmax, vmax=vmax)
        ax.set_title(f"{r}, t = {t[-1]:g} s", fontsize=8)
        ax.set_xlabel("top-ring point (by azimuth)", fontsize=7)
        ax.set_ylabel("oscillator", fontsize=7)
        ax.tick_params(labelsize=6)
    print()
    print("| run | W_NO row correlation at t = 0: 30° / 90° / 180° apart | at the end: 30° / 90° / 180° apart |")
    print("|---|---|---|")
    for r, c0, c1 in spec_rows:
        print(f"| {r} | {c0[0]:+.3f} / {c0[1]:+.3f} / {c0[2]:+.3f} | {c1[0]:+.3f} / {c1[1]:+.3f} / {c1[2]:+.3f} |")
    fig.suptitle("W_NO from the side's top ring to the 12 oscillators (M10 Fig. 9)", fontsize=10)
    fig.tight_layout()
    fig.savefig(os.path.join(a.figdir, "simple_wno.png"), dpi=110)
    plt.close(fig)
    # 4. Learning over time: antagonist correlation and weight change.
    fig, axs = plt.subplots(1, 2, figsize=(10, 3.6))
    for r in runs:
        t, W, _ = weights(os.path.join(a.out, r))
        corr = [antagonist_corr(Wk).mean() for Wk in W]
        change = [np.linalg.norm(Wk - W[0]) / np.linalg.norm(W[0]) for Wk in W]
        style = "-" if r.startswith("uniform") else "--"
        colour = f"C{seeds.index(int(r.split('seed')[1])) % 10}"  # one colour per seed
        axs[0].plot(t, corr, style, color=colour, lw=0.8, label=r)
        axs[1].plot(t, change, style, color=colour, lw=0.8, label=r)
    axs[0].axhline(0, color="k", lw=0.5)
    axs[0].set_xlabel("t [s]")
    axs[0].set_ylabel("mean antagonist W_NO row correlation")
    axs[1].set_xlabel("t [s]")
    axs[1].set_ylabel("‖W(t) − W_0‖ / ‖W_0‖")
    axs[1].legend(fontsize=6, ncol=2)
    fig.suptitle("learning over time (solid: uniform, dashed: uneven; a colour per seed)", fontsize=10)
    fig.tight_layout()
    fig.savefig(os.path.join(a.figdir, "simple_learning.png"), dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
