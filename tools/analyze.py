#!/usr/bin/python3
"""Analyses of one-joint-model runs (M10 §IV-A), called by `fetalsim analyze` and
`fetalsim compare`, or directly:

  analyze.py analyze RUN_DIR [--from T0] [--to T1] [--bins N]
      RUN_DIR/analysis/: direction.csv/png (top-view probability distribution of the upper
      link's direction over [T0, T1], M10 Fig. 8), wno_top_ring.csv/png (the learned W_NO from
      the 12 tactile points of the side's top ring to the 12 oscillators, M10 Fig. 9),
      timeseries.png (link direction, oscillator outputs, muscle activations), summary.csv.
  analyze.py analyze RUN_DIR [--times T,T,...]   (a run of a many-segment body: the fetus)
      RUN_DIR/analysis/: posture.png, contact_map.png, tactile.png, contact_windows.csv
      (tools/analyze_body.py); the posture at the times given (default: four over the run).
  analyze.py compare RUN_DIR1 RUN_DIR2 [--from T0] [--to T1] [--bins N]
      Jensen-Shannon divergence (bits, 0..1) between the two runs' direction distributions.

The direction is the upper link's axis (the z axis of the ball joint's M frame) projected on
the horizontal plane; the histogram spans ±sin(limit) with the bins given. If the window lies
beyond the run, the last tenth of the run is used and the figure says so.
"""
import argparse
import csv
import math
import os
import sys

import h5py
import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def columns(group):
    return [c.decode() if isinstance(c, bytes) else str(c) for c in group.attrs["columns"]]


def weight_matrix(f, name, index=slice(None), group="circuit_params"):
    """Snapshots `index` of the learned matrix `name` ("W_alpha" or "W_no"), shape (..., n, K).

    results.h5 stores each matrix as its own dataset (N, n, K); files written before that
    have one `data` row per snapshot (W_alpha then W_no, row-major), which is reshaped here.
    """
    g = f[group]
    if name in g:
        return g[name][index]
    K = f["model/tactile_points"].shape[0]
    P = g["data"][index]
    n = P.shape[-1] // (2 * K)
    W = P[..., : n * K] if name == "W_alpha" else P[..., n * K :]
    return W.reshape(P.shape[:-1] + (n, K))


def link_axis(q):
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    n = np.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    return np.stack([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)], axis=1)


# The default direction window: M10's last 1,000 s of a 10,000 s run.
DEFAULT_WINDOW = (9000.0, 10000.0)


class UsageError(Exception):
    """A window or run the analysis cannot take: exit 2 with the message."""


def window(t, t0, t1):
    """The window [t0, t1] (None: not given) on a run sampled at t. Without --from and --to,
    M10's 9,000-10,000 s, or the run's last tenth if it ends before 9,000 s; with them, the
    window given, its end clipped to the run's (said in the note), refused if it starts at or
    after the run's end."""
    if len(t) == 0:
        raise UsageError("the run has no samples of q")
    end = float(t[-1])
    if t0 is None and t1 is None:
        t0, t1 = DEFAULT_WINDOW
        if t0 >= end:
            return end * 0.9, end, f" (the run ends at {end:g} s: its last tenth)"
        return t0, min(t1, end), "" if t1 <= end else f" (clipped to the run's end, {end:g} s)"
    t0 = 0.0 if t0 is None else t0
    t1 = end if t1 is None else t1
    if t0 >= end:
        raise UsageError(f"--from {t0:g} s: the run ends at {end:g} s")
    if t1 > end:
        return t0, end, f" (--to {t1:g} s clipped to the run's end, {end:g} s)"
    return t0, t1, ""


def direction_histogram(run_dir, t0, t1, bins, limit_deg=30.0):
    with h5py.File(os.path.join(run_dir, "results.h5"), "r") as f:
        t = f["q/time"][:]
        q = f["q/data"][:]
    t0, t1, note = window(t, t0, t1)
    sel = (t >= t0) & (t <= t1)
    a = link_axis(q[sel])
    r = math.sin(math.radians(limit_deg)) * 1.15
    edges = np.linspace(-r, r, bins + 1)
    h, _, _ = np.histogram2d(a[:, 0], a[:, 1], bins=[edges, edges])
    h = h / max(h.sum(), 1)
    return h, edges, t0, t1, note


def write_matrix_csv(path, m, row_label, col_label):
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow([f"{row_label}\\{col_label}"] + list(range(m.shape[1])))
        for i, row in enumerate(m):
            w.writerow([i] + [f"{v:.9g}" for v in row])


def analyze(run_dir, t0, t1, bins):
    out = os.path.join(run_dir, "analysis")
    os.makedirs(out, exist_ok=True)
    name = os.path.basename(os.path.normpath(run_dir))
    # 1. Direction distribution (M10 Fig. 8).
    h, edges, a0, a1, note = direction_histogram(run_dir, t0, t1, bins)
    if note:
        print(f"analyze: {name}: direction window {a0:g}-{a1:g} s{note}")
    write_matrix_csv(os.path.join(out, "direction.csv"), h, "x_bin", "y_bin")
    fig, ax = plt.subplots(figsize=(5.2, 4.6))
    im = ax.imshow(h.T, origin="lower", extent=[edges[0], edges[-1], edges[0], edges[-1]], cmap="magma")
    circle = plt.Circle((0, 0), math.sin(math.radians(30)), fill=False, color="w", lw=0.8, ls="--")
    ax.add_patch(circle)
    ax.set_xlabel("link axis x")
    ax.set_ylabel("link axis y")
    ax.set_title(f"{name}: direction, {a0:g}-{a1:g} s{note}", fontsize=8)
    fig.colorbar(im, ax=ax, label="probability")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "direction.png"), dpi=120)
    plt.close(fig)
    with h5py.File(os.path.join(run_dir, "results.h5"), "r") as f:
        # 2. W_NO from the side's top ring to the oscillators (M10 Fig. 9).
        have_w = "circuit_params" in f and len(f["circuit_params/time"]) > 0 and "model" in f
        if have_w:
            tp = f["model/tactile_points"][:]
            W_no = weight_matrix(f, "W_no", -1)
            t_w = f["circuit_params/time"][-1]
            n = W_no.shape[0]
            top = int(tp[tp[:, 3] == 0, 4].max())
            idx = np.where((tp[:, 3] == 0) & (tp[:, 4] == top))[0]
            az = np.degrees(np.arctan2(tp[idx, 1], tp[idx, 0])) % 360
            idx = idx[np.argsort(az)]
            az = np.sort(az)
            M = W_no[:, idx]
            write_matrix_csv(os.path.join(out, "wno_top_ring.csv"), M, "oscillator", "tactile_point")
            fig, ax = plt.subplots(figsize=(5.6, 4.6))
            vmax = np.max(np.abs(M)) or 1
            im = ax.imshow(M, cmap="RdBu_r", vmin=-vmax, vmax=vmax)
            ax.set_xticks(range(len(idx)))
            ax.set_xticklabels([f"{a:.0f}" for a in az], rotation=90, fontsize=6)
            ax.set_yticks(range(n))
            ax.set_yticklabels([f"NO{j} ({30 * j}°)" for j in range(n)], fontsize=6)
            ax.set_xlabel("tactile point (azimuth, deg)")
            ax.set_title(f"{name}: W_NO top side ring at t = {t_w:g} s", fontsize=8)
            fig.colorbar(im, ax=ax)
            fig.tight_layout()
            fig.savefig(os.path.join(out, "wno_top_ring.png"), dpi=120)
            plt.close(fig)
        # 3. Time series.
        t = f["q/time"][:]
        axis = link_axis(f["q/data"][:])
        c = f["circuit"]
        tc = c["time"][:]
        cc = columns(c)
        v = c["data"][:, [i for i, k in enumerate(cc) if k.endswith("no_v")]]
        yno = np.clip(0.25 * v + 0.34, 0, 1)
        m = f["muscles"]
        mc = columns(m)
        act = m["data"][:, [i for i, k in enumerate(mc) if k.endswith("activation")]]
        tm = m["time"][:]
    # The last 20 s of the run (a long run's whole series is unreadable).
    z0 = max(0.0, t[-1] - 20.0)
    zq, zc, zm = t >= z0, tc >= z0, tm >= z0
    fig, axs = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    axs[0].plot(t[zq], axis[zq, 0], lw=0.8, label="axis x")
    axs[0].plot(t[zq], axis[zq, 1], lw=0.8, label="axis y")
    axs[0].set_ylabel("link direction")
    axs[0].legend(fontsize=7)
    axs[1].plot(tc[zc], yno[zc], lw=0.7)
    axs[1].set_ylabel("y_NO (12)")
    axs[2].plot(tm[zm], act[zm], lw=0.7)
    axs[2].set_ylabel("activation (12)")
    axs[2].set_xlabel("time [s]")
    axs[0].set_title(f"{name}: the last {t[-1] - z0:g} s", fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "timeseries.png"), dpi=110)
    plt.close(fig)
    # Summary numbers.
    tilt = np.degrees(np.arccos(np.clip(axis[:, 2], -1, 1)))
    with open(os.path.join(out, "summary.csv"), "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["quantity", "value"])
        w.writerow(["window_from_s", a0])
        w.writerow(["window_to_s", a1])
        w.writerow(["mean_tilt_deg", f"{tilt[(t >= a0) & (t <= a1)].mean():.6g}"])
        w.writerow(["mean_y_no", f"{yno.mean():.6g}"])
        w.writerow(["max_activation", f"{act.max():.6g}"])
    for p in sorted(os.listdir(out)):
        print("analysis:", os.path.join(out, p))


def js_divergence(p, q):
    p = p.ravel() / p.sum()
    q = q.ravel() / q.sum()
    m = 0.5 * (p + q)

    def kl(a, b):
        s = a > 0
        return float(np.sum(a[s] * np.log2(a[s] / b[s])))

    return 0.5 * kl(p, m) + 0.5 * kl(q, m)


def is_one_joint_run(f):
    """A run of the one-joint model: one link on a ball joint (q its quaternion) with its
    circuit and muscles."""
    return "q" in f and f["q/data"].ndim == 2 and f["q/data"].shape[1] == 4 and "circuit" in f and "muscles" in f


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("command", choices=["analyze", "compare"])
    ap.add_argument("dirs", nargs="+")
    ap.add_argument("--from", dest="t0", type=float, default=None,
                    help="start of the direction window [s] (default: 9000, or the run's last tenth)")
    ap.add_argument("--to", dest="t1", type=float, default=None, help="end of the window [s] (default: 10000)")
    ap.add_argument("--bins", type=int, default=24)
    ap.add_argument("--times", default="", help="posture times of a body run, comma-separated [s]")
    a = ap.parse_args()

    def fail(msg):
        print(f"{a.command}: {msg}", file=sys.stderr)
        sys.exit(2)

    if not 1 <= a.bins <= 1000:
        fail(f"--bins {a.bins}: a number of bins per axis from 1 to 1000 expected")
    for opt, v in (("--from", a.t0), ("--to", a.t1)):
        if v is not None and not (math.isfinite(v) and v >= 0):
            fail(f"{opt} {v:g}: a time of at least 0 s expected")
    if a.t0 is not None and a.t1 is not None and not a.t0 < a.t1:
        fail(f"--from {a.t0:g} s is not before --to {a.t1:g} s")
    for d in a.dirs:
        if not os.path.exists(os.path.join(d, "results.h5")):
            fail(f"{d}: no results.h5")
    kinds = {}
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import analyze_body  # noqa: E402

    for d in a.dirs:
        with h5py.File(os.path.join(d, "results.h5"), "r") as f:
            kinds[d] = "body" if analyze_body.is_body_run(f) else "one_joint" if is_one_joint_run(f) else None
            end = float(f["q/time"][-1]) if "q" in f and len(f["q/time"]) else 0.0
        if kinds[d] is None:
            fail(f"{d}: neither a one-joint model run (a link with its circuit and muscles) nor a body run "
                 "(segments with skins and poses): nothing this command reads")
        if a.command == "compare" and kinds[d] != "one_joint":
            fail(f"{d}: not a one-joint model run; compare reads the link's direction distribution (M10 Fig. 8)")
        kinds[d] = (kinds[d], end)
    try:
        if a.command == "analyze":
            try:
                times = [float(x) for x in a.times.split(",") if x.strip()]
            except ValueError:
                fail(f"--times {a.times!r}: comma-separated numbers expected")
            for d in a.dirs:
                kind, end = kinds[d]
                if kind == "body":
                    bad = [x for x in times if not (math.isfinite(x) and 0 <= x <= end)]
                    if bad:
                        fail(f"{d}: --times {', '.join(f'{x:g}' for x in bad)}: the run lasts {end:g} s")
                    analyze_body.analyze_body(d, times)
                else:
                    if times:
                        fail("--times draws a body run's postures; this is a one-joint model run")
                    analyze(d, a.t0, a.t1, a.bins)
        else:
            if len(a.dirs) != 2:
                fail("two run folders expected")
            h1, _, s0, s1, n1 = direction_histogram(a.dirs[0], a.t0, a.t1, a.bins)
            h2, _, r0, r1, n2 = direction_histogram(a.dirs[1], a.t0, a.t1, a.bins)
            print(f"jensen_shannon_bits = {js_divergence(h1, h2):.6f}")
            print(f"windows = [{s0:g}, {s1:g}]{n1} and [{r0:g}, {r1:g}]{n2} s; bins = {a.bins}x{a.bins}")
    except UsageError as e:
        fail(str(e))


if __name__ == "__main__":
    main()
