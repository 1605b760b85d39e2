#!/usr/bin/python3
"""Statistics of an integrator study's long runs (`fetalsim study integrators --statistics`):

  study_statistics.py [--] DIR

reads DIR/runs.csv (one run folder per configuration and seed, the reference's label
"reference") and writes DIR/statistics.csv and DIR/statistics.png.

The one-joint model (no body of many segments): the top-view direction distribution of the
upper link over the second half of each run (tools/analyze.py's direction_histogram, 24x24
bins); the distance of a run to the reference at the same seed is the Jensen-Shannon
divergence in bits (0..1), as `fetalsim compare` gives it.

The fetus (a body run, tools/analyze_body.py): the jerk index per site (the mean over the
windows of the jerk_windows group, when the scenario samples it) and the hand-face contact
fraction per hand (share of the contact group's samples with hfc_<hand> > 0); the distance is
the largest relative jerk difference over the sites and the largest hfc fraction difference
over the hands; with muscles and the contact reducers, also the wall-contact time (the mean
per-window wall_contact_fraction of contact_windows) and each muscle's mean activation over the
second half of the run (the largest difference over the muscles).

Yardstick: the reference's seed-to-seed spread, the mean of the same distance over every pair
of the reference's seeds. A configuration whose distance to the reference is well below that
spread changes the statistics less than another seed does.
"""
import csv
import itertools
import os
import sys

import h5py
import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import analyze  # noqa: E402
import analyze_body  # noqa: E402

BINS = 24


def run_statistics(run_dir):
    """('direction', histogram) for the one-joint model; ('body', {jerk: {...}, hfc: {...}}) for a body."""
    path = os.path.join(run_dir, "results.h5")
    with h5py.File(path, "r") as f:
        body = analyze_body.is_body_run(f)
        if not body:
            t = f["q/time"][:]
            end = float(t[-1]) if len(t) else 0.0
        else:
            jerk, hfc = {}, {}
            if "jerk_windows" in f and f["jerk_windows/data"].shape[0] > 0:
                data = f["jerk_windows/data"][:]
                for i, c in enumerate(analyze.columns(f["jerk_windows"])):
                    jerk[c.replace(".jerk_mean", "")] = float(np.mean(data[:, i]))
            if "contact" in f and f["contact/data"].shape[0] > 0:
                data = f["contact/data"][:]
                for i, c in enumerate(analyze.columns(f["contact"])):
                    if c.startswith("hfc_") and not c.endswith("_force"):
                        hfc[c[4:]] = float(np.mean(data[:, i] > 0))
            # Wall-contact time: the mean over the windows of the per-window fraction.
            wall = None
            if "contact_windows" in f and f["contact_windows/data"].shape[0] > 0:
                cols = analyze.columns(f["contact_windows"])
                if "wall_contact_fraction" in cols:
                    wall = float(np.mean(f["contact_windows/data"][:, cols.index("wall_contact_fraction")]))
            # Activation per muscle: its mean over the second half of the run (muscle bank states).
            act = {}
            if "muscles" in f and f["muscles/data"].shape[0] > 0:
                t = f["muscles/time"][:]
                keep = t >= t[-1] / 2
                data = f["muscles/data"][keep, :]
                for i, c in enumerate(analyze.columns(f["muscles"])):
                    if c.endswith(".activation"):
                        act[c[: -len(".activation")]] = float(np.mean(data[:, i]))
            return "body", {"jerk": jerk, "hfc": hfc, "wall": wall, "activation": act}
    h, _, _, _, _ = analyze.direction_histogram(run_dir, end / 2, end, BINS)
    return "direction", h


def distance(kind, a, b):
    """Distances between two runs' statistics: a dict name -> value."""
    if kind == "direction":
        return {"js_bits": analyze.js_divergence(a, b)}
    out = {}
    common = [s for s in a["jerk"] if s in b["jerk"] and b["jerk"][s] > 0]
    if common:
        out["jerk_rel"] = max(abs(a["jerk"][s] - b["jerk"][s]) / b["jerk"][s] for s in common)
    hands = [h for h in a["hfc"] if h in b["hfc"]]
    if hands:
        out["hfc_diff"] = max(abs(a["hfc"][h] - b["hfc"][h]) for h in hands)
    if a.get("wall") is not None and b.get("wall") is not None:
        out["wall_contact_diff"] = abs(a["wall"] - b["wall"])
    muscles = [m for m in a.get("activation", {}) if m in b.get("activation", {})]
    if muscles:
        out["activation_diff"] = max(abs(a["activation"][m] - b["activation"][m]) for m in muscles)
    return out


def main():
    args = [a for a in sys.argv[1:] if a != "--"]
    if len(args) != 1:
        print("study_statistics: one study folder expected", file=sys.stderr)
        sys.exit(2)
    d = args[0]
    try:
        with open(os.path.join(d, "runs.csv"), newline="") as fh:
            runs = list(csv.DictReader(fh))
    except OSError as e:
        print(f"study_statistics: {e}", file=sys.stderr)
        sys.exit(2)
    stats = {}
    for r in runs:
        if r["status"] == "ok":
            try:
                stats[(r["label"], r["seed"])] = run_statistics(os.path.join(d, r["folder"]))
            except (OSError, KeyError, IndexError) as e:
                print(f"study_statistics: {r['folder']}: {e}: skipped", file=sys.stderr)
    ref_seeds = [r["seed"] for r in runs if r["label"] == "reference" and (r["label"], r["seed"]) in stats]
    if not ref_seeds:
        print("study_statistics: no successful reference run", file=sys.stderr)
        sys.exit(1)
    kind = stats[("reference", ref_seeds[0])][0]
    # The yardstick: the reference's seed-to-seed spread (mean over pairs of seeds).
    pairs = [distance(kind, stats[("reference", a)][1], stats[("reference", b)][1])
             for a, b in itertools.combinations(ref_seeds, 2)]
    names = sorted({k for p in pairs for k in p} |
                   {k for (lab, s), (_, v) in stats.items() if lab != "reference"
                    for k in distance(kind, v, stats[("reference", ref_seeds[0])][1])})
    spread = {n: (float(np.mean([p[n] for p in pairs if n in p])) if any(n in p for p in pairs) else float("nan"))
              for n in names}
    rows = []
    for r in runs:
        key = (r["label"], r["seed"])
        ref_key = ("reference", r["seed"])
        row = {k: r[k] for k in ("label", "family", "rtol", "atol", "fixed_step", "seed", "wall_s", "status")}
        if r["label"] != "reference" and key in stats and ref_key in stats:
            dist = distance(kind, stats[key][1], stats[ref_key][1])
        else:
            dist = {}
        for n in names:
            row[f"{n}_to_reference"] = f"{dist[n]:.6g}" if n in dist else ""
            row[f"{n}_reference_spread"] = f"{spread[n]:.6g}" if spread[n] == spread[n] else ""
        rows.append(row)
    out_csv = os.path.join(d, "statistics.csv")
    with open(out_csv, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    print("study:", out_csv)
    for n in names:
        print(f"study: reference seed-to-seed spread ({n}): {spread[n]:.4g} over {len(pairs)} pair(s) of seeds")

    # Figure: per observable, each configuration's mean distance over the seeds against its
    # mean wall time, one line per family, the reference's spread as a band.
    fig, axes = plt.subplots(1, max(len(names), 1), figsize=(5.5 * max(len(names), 1), 4.5), squeeze=False)
    families = [f for f in dict.fromkeys(r["family"] for r in rows) if f != "reference"]
    for j, n in enumerate(names):
        ax = axes[0][j]
        for fam in families:
            pts = {}
            for r in rows:
                v = r[f"{n}_to_reference"]
                if r["family"] == fam and v:
                    pts.setdefault(r["label"], []).append((float(r["wall_s"]), float(v)))
            xy = sorted((np.mean([p[0] for p in v]), np.mean([p[1] for p in v])) for v in pts.values())
            if xy:
                ax.plot([p[0] for p in xy], [max(p[1], 1e-12) for p in xy], marker="o", label=fam)
        if spread[n] == spread[n] and spread[n] > 0:
            ax.axhspan(spread[n] / 10, spread[n], color="0.85", zorder=0, label="reference seed-to-seed spread")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("wall time per run [s]")
        ax.set_ylabel(f"{n}, distance to the reference (same seed)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    out_png = os.path.join(d, "statistics.png")
    fig.savefig(out_png, dpi=110)
    print("study:", out_png)


if __name__ == "__main__":
    main()
