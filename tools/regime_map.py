#!/usr/bin/python3
"""Regime map of the one-joint model from the runs of tools/regime_map.sh.

usage: regime_map.py OUT [--skip 20]

For each run OUT/itonic<I>_<units>/ (after the first SKIP seconds, the initial burst):
  osc_fraction   fraction of 5 s windows in which an oscillator's output y_NO swings by more
                 than 0.05 (5 % of its range), averaged over the 12 oscillators
  mean_y_no      mean oscillator output
  link_speed     mean angular speed of the upper link, rad/s
  excursion      largest range of the link axis's horizontal projection (x or y); the 30°
                 cone spans ±0.5, so 1.0 is a sweep across the whole cone
  peak_power     share of the link direction's spectral power (x and y of the axis, mean
                 removed) in its dominant peak (± 2 bins)
  class          resting (excursion < 0.2: the link stays near one posture, usually on its
                 limit; "resting, tremor" if it still moves faster than 0.05 rad/s on average),
                 else limit cycle (peak_power >= 0.5) or irregular
Writes OUT/regime_map.csv and OUT/regime_map.png.
"""
import argparse
import csv
import os
import re

import h5py
import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def cols(g):
    return [c.decode() if isinstance(c, bytes) else str(c) for c in g.attrs["columns"]]


def measure(run, skip):
    with h5py.File(os.path.join(run, "results.h5"), "r") as f:
        tc = f["circuit/time"][:]
        cc = cols(f["circuit"])
        v = f["circuit/data"][:, [i for i, k in enumerate(cc) if k.endswith("no_v")]]
        tu = f["u/time"][:]
        u = f["u/data"][:]
        tq = f["q/time"][:]
        q = f["q/data"][:]
    yno = np.clip(0.25 * v + 0.34, 0, 1)
    sel = tc >= skip
    yno, tc = yno[sel], tc[sel]
    rate = 1.0 / np.median(np.diff(tc))
    win = max(int(round(5 * rate)), 2)
    nwin = len(tc) // win
    osc = []
    for j in range(yno.shape[1]):
        r = [np.ptp(yno[k * win:(k + 1) * win, j]) for k in range(nwin)]
        osc.append(np.mean(np.array(r) > 0.05) if nwin else 0.0)
    speed = np.linalg.norm(u[tu >= skip], axis=1).mean()
    w, x, y, z = q[tq >= skip].T
    ax = np.stack([2 * (x * z + w * y), 2 * (y * z - w * x)], axis=1)
    ax = ax - ax.mean(axis=0)
    power = (np.abs(np.fft.rfft(ax[:, 0])) ** 2 + np.abs(np.fft.rfft(ax[:, 1])) ** 2)[1:]
    k = int(np.argmax(power))
    peak = power[max(0, k - 2):k + 3].sum() / max(power.sum(), 1e-300)
    f_peak = (k + 1) / (tq[tq >= skip][-1] - skip)
    o = float(np.mean(osc))
    excursion = float(max(np.ptp(ax[:, 0]), np.ptp(ax[:, 1])))
    if excursion < 0.2:
        cls = "resting, tremor" if speed > 0.05 else "resting"
    else:
        cls = "limit cycle" if peak >= 0.5 else "irregular"
    return dict(osc_fraction=o, mean_y_no=float(yno.mean()), link_speed=float(speed), excursion=excursion,
                peak_power=float(peak), peak_hz=float(f_peak), cls=cls)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out")
    ap.add_argument("--skip", type=float, default=20.0)
    a = ap.parse_args()
    rows = []
    for d in sorted(os.listdir(a.out)):
        m = re.match(r"itonic([0-9.]+)_(nA|normalised)$", d)
        status = os.path.join(a.out, d, "status.toml")
        if not m or not os.path.exists(status) or 'status = "complete"' not in open(status).read():
            continue  # not finished (yet)
        r = measure(os.path.join(a.out, d), a.skip)
        r.update(i_tonic=float(m.group(1)), units=m.group(2))
        rows.append(r)
    if not rows:
        raise SystemExit("regime_map: no runs found")
    keys = ["i_tonic", "units", "osc_fraction", "mean_y_no", "link_speed", "excursion", "peak_power", "peak_hz", "cls"]
    with open(os.path.join(a.out, "regime_map.csv"), "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(keys)
        for r in sorted(rows, key=lambda r: (r["units"], r["i_tonic"])):
            w.writerow([f"{r[k]:.4g}" if isinstance(r[k], float) else r[k] for k in keys])
    its = sorted({r["i_tonic"] for r in rows})
    units = ["nA", "normalised"]
    fig, axs = plt.subplots(1, 3, figsize=(16, 3.6))
    for ax, key, label in [(axs[0], "osc_fraction", "oscillating fraction"), (axs[1], "excursion", "excursion (1 = across the cone)"),
                           (axs[2], "link_speed", "link speed [rad/s]")]:
        M = np.full((2, len(its)), np.nan)
        for r in rows:
            M[units.index(r["units"]), its.index(r["i_tonic"])] = r[key]
        im = ax.imshow(M, cmap="viridis", aspect="auto")
        for r in rows:
            ax.text(its.index(r["i_tonic"]), units.index(r["units"]), r["cls"].replace(", ", "\n"), ha="center",
                    va="center", fontsize=6.5, color="w")
        ax.set_xticks(range(len(its)))
        ax.set_xticklabels([f"{i:g}" for i in its])
        ax.set_yticks([0, 1])
        ax.set_yticklabels(["Ib in nA", "Ib normalised"])
        ax.set_xlabel("I_tonic")
        ax.set_title(label, fontsize=9)
        fig.colorbar(im, ax=ax)
    fig.suptitle(f"one-joint model regimes (after the first {a.skip:g} s)", fontsize=10)
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, "regime_map.png"), dpi=120)
    print(open(os.path.join(a.out, "regime_map.csv")).read())


if __name__ == "__main__":
    main()
