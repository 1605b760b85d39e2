#!/usr/bin/python3
"""Draw the tactile layouts of one-joint-model runs (from /model/tactile_points of results.h5):
the upper link's side unrolled (azimuth × height) and its top disc, with the 12 muscles'
azimuths marked.

usage: plot_tactile.py OUT.png RUN_DIR [RUN_DIR...]
"""
import math
import os
import sys

import h5py
import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

out, runs = sys.argv[1], sys.argv[2:]
fig, axs = plt.subplots(len(runs), 2, figsize=(9, 3.4 * len(runs)), squeeze=False)
for row, run in enumerate(runs):
    with h5py.File(os.path.join(run, "results.h5"), "r") as f:
        tp = f["model/tactile_points"][:]
        mus = f["model/muscles"][:]
    side, top = tp[tp[:, 3] == 0], tp[tp[:, 3] == 1]
    az = np.degrees(np.arctan2(side[:, 1], side[:, 0])) % 360
    ax = axs[row, 0]
    ax.scatter(az, side[:, 2] * 100, s=14)
    for a in mus[:, 0]:
        ax.axvline(a, color="0.8", lw=0.6, zorder=0)
    ax.set_xlim(0, 360)
    ax.set_xlabel("azimuth [deg] (grey: muscle lines)")
    ax.set_ylabel("height above joint [cm]")
    ax.set_title(f"{os.path.basename(os.path.normpath(run))}: side, {len(side)} points", fontsize=9)
    ax = axs[row, 1]
    ax.add_patch(plt.Circle((0, 0), 2.5, fill=False, color="0.5"))
    for a in mus[:, 0]:
        ax.plot([0, 2.5 * math.cos(math.radians(a))], [0, 2.5 * math.sin(math.radians(a))], color="0.85", lw=0.6, zorder=0)
    ax.scatter(top[:, 0] * 100, top[:, 1] * 100, s=14, color="C1")
    ax.set_aspect("equal")
    ax.set_xlim(-2.8, 2.8)
    ax.set_ylim(-2.8, 2.8)
    ax.set_title(f"top disc, {len(top)} points (cm)", fontsize=9)
fig.tight_layout()
fig.savefig(out, dpi=110)
print("figure:", out)
