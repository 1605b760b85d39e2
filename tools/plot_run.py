#!/usr/bin/python3
"""Figures of a fetalsim run folder: one PNG per output group of results.h5 (time series of
up to 12 columns; for a group of weight matrices, each matrix's RMS change since the first
snapshot) and, when the run has an energy group, the relative energy drift.

usage: tools/plot_run.py RUN_DIR            writes RUN_DIR/figures/*.png
"""
import os
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def plot_matrices(run_dir, out, name, grp, t):
    """RMS change of each matrix since the first snapshot, read one snapshot at a time (a
    snapshot of the fetal model's weights is megabytes)."""
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for m in grp.attrs["matrices"]:
        m = m.decode() if isinstance(m, bytes) else str(m)
        ds = grp[m]
        w0 = ds[0]
        rms = [np.sqrt(np.mean((ds[i] - w0) ** 2)) for i in range(len(t))]
        ax.plot(t, rms, lw=0.9, marker=".", label=f"{m} ({ds.shape[1]}x{ds.shape[2]})")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("RMS change since the first snapshot")
    ax.set_title(f"{os.path.basename(os.path.normpath(run_dir))}: {name}")
    ax.legend(fontsize=7, loc="best")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    p = os.path.join(out, f"{name}.png")
    fig.savefig(p, dpi=110)
    plt.close(fig)
    return p


def main(run_dir):
    path = os.path.join(run_dir, "results.h5")
    if not os.path.exists(path):
        sys.exit(f"plot_run: {path} not found")
    out = os.path.join(run_dir, "figures")
    os.makedirs(out, exist_ok=True)
    written = []
    with h5py.File(path, "r") as f:
        for name, grp in f.items():
            if name == "solver" or "time" not in grp:
                continue
            t = grp["time"][:]
            if "matrices" in grp.attrs:
                if len(t) > 0:
                    written.append(plot_matrices(run_dir, out, name, grp, t))
                continue
            data = grp["data"][:]
            cols = [c.decode() if isinstance(c, bytes) else str(c) for c in grp.attrs["columns"]]
            if len(t) == 0:
                continue
            fig, ax = plt.subplots(figsize=(8, 4.5))
            for j in range(min(12, data.shape[1])):
                ax.plot(t, data[:, j], lw=0.9, label=cols[j])
            ax.set_xlabel("time [s]")
            ax.set_title(f"{os.path.basename(os.path.normpath(run_dir))}: {name}")
            ax.legend(fontsize=7, ncol=3, loc="best")
            ax.grid(alpha=0.3)
            fig.tight_layout()
            p = os.path.join(out, f"{name}.png")
            fig.savefig(p, dpi=110)
            plt.close(fig)
            written.append(p)
            if name == "energy" and "total" in cols:
                e = data[:, cols.index("total")]
                kin = data[:, cols.index("kinetic")]
                scale = max(np.max(np.abs(kin)), 1e-300)
                fig, ax = plt.subplots(figsize=(8, 3.5))
                ax.plot(t, (e - e[0]) / scale, lw=0.9)
                ax.set_xlabel("time [s]")
                ax.set_ylabel("(E - E(0)) / max kinetic")
                ax.set_title("energy drift (limit damping dissipates, if limits are on)")
                ax.grid(alpha=0.3)
                fig.tight_layout()
                p = os.path.join(out, "energy_drift.png")
                fig.savefig(p, dpi=110)
                plt.close(fig)
                written.append(p)
    for p in written:
        print("figure:", p)


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
