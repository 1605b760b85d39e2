#!/usr/bin/python3
"""Work-precision figure of an integrator study (`fetalsim study integrators`):

  plot_study.py [--] DIR

reads DIR/study.csv and DIR/study.json and writes DIR/work_precision.png: one panel per
observable (state RMS, sites, energy when the model has them), the error at the horizon
against wall time (top row) and against RHS evaluations (bottom row), log-log, one line per
family. The grey band is where an error is below 10x the reference's own error estimate (not
resolved by the reference); its upper edge is at 10x, the dashed line at the estimate.
"""
import csv
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

OBSERVABLES = [
    ("err_state_rms", "state, weighted RMS", "state_rms"),
    ("err_sites_m", "sites, max |Δp| [m]", "sites_m"),
    ("err_energy_J", "energy, |ΔE| [J]", "energy_J"),
]


def read_rows(path):
    with open(path, newline="") as fh:
        lines = [ln for ln in fh if not ln.startswith("#")]
    return list(csv.DictReader(lines))


def num(s):
    try:
        return float(s)
    except (TypeError, ValueError):
        return float("nan")


def main():
    args = [a for a in sys.argv[1:] if a != "--"]
    if len(args) != 1:
        print("plot_study: one study folder expected", file=sys.stderr)
        sys.exit(2)
    d = args[0]
    try:
        rows = read_rows(os.path.join(d, "study.csv"))
        with open(os.path.join(d, "study.json")) as fh:
            meta = json.load(fh)
    except OSError as e:
        print(f"plot_study: {e}", file=sys.stderr)
        sys.exit(2)
    runs = [r for r in rows if r["status"] == "ok" and not r["label"].startswith("reference")]
    obs = [o for o in OBSERVABLES if o[0] in rows[0] and any(num(r[o[0]]) == num(r[o[0]]) for r in runs)] if rows else []
    if not obs:
        print("plot_study: no successful runs to plot", file=sys.stderr)
        sys.exit(1)
    families = []
    for r in runs:
        if r["family"] not in families:
            families.append(r["family"])
    fig, axes = plt.subplots(2, len(obs), figsize=(5.2 * len(obs), 8.4), squeeze=False)
    markers = "osD^v<>px*h"
    for j, (col, title, key) in enumerate(obs):
        ref = meta.get("reference_error", {}).get(key)
        for i, (xcol, xlabel) in enumerate([("wall_s", "wall time [s]"), ("rhs_evals", "RHS evaluations")]):
            ax = axes[i][j]
            ys_all = []
            for k, fam in enumerate(families):
                pts = [(num(r[xcol]), num(r[col])) for r in runs if r["family"] == fam]
                pts = [(x, y) for x, y in pts if x > 0 and y == y]
                if not pts:
                    continue
                pts.sort()
                # An error of exactly 0 cannot go on a log axis: drawn at the floor below.
                ys_all += [y for _, y in pts if y > 0]
                ax.plot([p[0] for p in pts], [p[1] for p in pts], marker=markers[k % len(markers)], label=fam)
            if ref is not None and ref > 0:
                lo = min(ys_all + [ref]) / 10
                ax.axhspan(lo, 10 * ref, color="0.85", zorder=0, label="below 10x reference error")
                ax.axhline(ref, color="0.4", ls="--", lw=1, label="reference error estimate")
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel(xlabel)
            ax.set_ylabel(title)
            ax.grid(True, which="both", alpha=0.3)
            if i == 0:
                ax.set_title(title)
    axes[0][0].legend(fontsize=7)
    fig.suptitle(f"{os.path.basename(meta['scenario'])}: error at t = {meta['horizon_s']:g} s against the reference "
                 f"({meta['reference_keys']})", fontsize=9)
    fig.tight_layout()
    out = os.path.join(d, "work_precision.png")
    fig.savefig(out, dpi=110)
    print("study:", out)


if __name__ == "__main__":
    main()
