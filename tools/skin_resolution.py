#!/usr/bin/env python3
"""The physics skin's convergence table (tools/skin_resolution.sh): each run against the first.

usage: skin_resolution.py OUT REF RUN...

Per run: physics faces, steps, CPU s (user time of the run), the end sites' largest distance
from the reference's over the run (mm), the wall and self-contact force and contact area (RMS
of the difference over the run's samples relative to the reference's RMS, %), the segments'
wall and self-contact forces (the same over all segments' columns), and hand-face contact time
(s, per hand summed).
"""
import sys

import h5py
import numpy as np


def load(out, run):
    with h5py.File(f"{out}/{run}/results.h5", "r") as f:
        d = {}
        for g in ("sites", "contact", "segment_forces"):
            cols = [c.decode() if isinstance(c, bytes) else str(c) for c in f[g].attrs["columns"]]
            d[g] = (cols, f[g + "/data"][()], f[g + "/time"][()])
        d["steps"] = int(f["solver/stats"][-1, 0])
    with open(f"{out}/{run}.time") as t:
        d["cpu"], d["rss"] = (float(x) for x in t.read().split()[:2])
    with open(f"{out}/{run}.log") as log:
        for line in log:
            if line.startswith("model:") and "physics faces" in line:
                d["faces"] = int(line.split(" physics faces")[0].rsplit("(", 1)[1])
    return d


def col(d, g, name):
    cols, data, _ = d[g]
    return data[:, cols.index(name)]


def rel_rms(a, b):
    ref = np.sqrt(np.mean(a * a))
    return 100.0 * np.sqrt(np.mean((a - b) ** 2)) / ref if ref > 0 else float("nan")


def main():
    out, ref_name, runs = sys.argv[1], sys.argv[2], sys.argv[3:]
    ref = load(out, ref_name)
    with h5py.File(f"{out}/{ref_name}/results.h5", "r") as f:
        period = float(np.diff(f["contact/time"][()][:2])[0])
    ends = sorted({c.split(".")[0] for c in ref["sites"][0] if c.endswith("_end.px")})
    print(f"reference: {ref_name}; end sites {', '.join(ends)}; contact sampled every {period * 1e3:g} ms")
    hdr = ("run", "faces", "steps", "CPU s", "end mm", "wall F %", "self F %", "wall A %", "self A %",
           "seg F %", "HFC s (ref)")
    print(" | ".join(hdr))
    hfc_cols = [c for c in ref["contact"][0] if c.startswith("hfc_") and not c.endswith("_force")]
    hfc_ref = sum(col(ref, "contact", c).sum() for c in hfc_cols) * period
    for run in [ref_name] + runs:
        d = load(out, run)
        end = 0.0
        for e in ends:
            p = np.stack([col(d, "sites", f"{e}.p{a}") - col(ref, "sites", f"{e}.p{a}") for a in "xyz"], axis=1)
            end = max(end, float(np.linalg.norm(p, axis=1).max()))
        cells = [rel_rms(col(ref, "contact", c), col(d, "contact", c))
                 for c in ("wall_force", "self_force", "wall_area", "self_area")]
        sf_ref, sf = ref["segment_forces"][1], d["segment_forces"][1]
        seg = 100.0 * np.sqrt(np.mean((sf - sf_ref) ** 2)) / np.sqrt(np.mean(sf_ref ** 2))
        hfc = sum(col(d, "contact", c).sum() for c in hfc_cols) * period
        print(" | ".join([run, str(d.get("faces", "?")), str(d["steps"]), f"{d['cpu']:.1f}",
                          f"{1e3 * end:.3g}"] + [f"{x:.3g}" for x in cells] + [f"{seg:.3g}", f"{hfc:.3f} ({hfc_ref:.3f})"]))


if __name__ == "__main__":
    main()
