#!/usr/bin/env python3
"""The physics skin's convergence table (tools/skin_resolution.sh): each run against the first.

usage: skin_resolution.py runs OUT REF RUN...     the runs against the reference run
       skin_resolution.py states OUT REF          the reference run's states (t q u per line)
       skin_resolution.py forces OUT REF NAME...   forces_NAME.txt (bench/skin_forces) against forces_REF.txt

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
        cols = [c.decode() if isinstance(c, bytes) else str(c) for c in f["solver"].attrs["columns"]]
        d["steps"] = int(f["solver/stats"][-1, cols.index("steps")])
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


def states(out, run):
    with h5py.File(f"{out}/{run}/results.h5", "r") as f:
        tq, q = f["q/time"][()], f["q/data"][()]
        tu, u = f["u/time"][()], f["u/data"][()]
    if len(tq) != len(tu) or np.abs(tq - tu).max() > 0:
        sys.exit("skin_resolution.py: q and u are not sampled at the same times")
    for i in range(len(tq)):
        print(" ".join([f"{tq[i]:.17g}"] + [f"{x:.17g}" for x in q[i]] + [f"{x:.17g}" for x in u[i]]))


def forces(out, ref_name, names):
    """Per physics skin at the same states: the totals' and areas' RMS difference relative to
    the reference's RMS (%), the segments' force vectors' RMS difference relative to their RMS
    magnitude (%), and the largest segment force difference (mN)."""
    def load_f(name):
        with open(f"{out}/forces_{name}.txt") as f:
            head = f.readline()
            faces = int(head.split(";")[-1].split()[0])
        return faces, np.loadtxt(f"{out}/forces_{name}.txt", comments="#")
    rf, R = load_f(ref_name)
    print(f"at the reference run's {R.shape[0]} states, against {ref_name} ({rf} physics faces):")
    print("skin | faces | wall F % | self F % | wall A % | self A % | segment F % | largest segment dF mN")
    for name in [ref_name] + names:
        faces, D = load_f(name)
        cells = [rel_rms(R[:, k], D[:, k]) for k in (1, 2, 3, 4)]
        seg_r = R[:, 5:].reshape(R.shape[0], -1, 3)
        seg_d = D[:, 5:].reshape(D.shape[0], -1, 3)
        dn = np.linalg.norm(seg_d - seg_r, axis=2)
        seg = 100.0 * np.sqrt(np.mean(dn ** 2)) / np.sqrt(np.mean(np.linalg.norm(seg_r, axis=2) ** 2))
        print(" | ".join([name, str(faces)] + [f"{x:.3g}" for x in cells] + [f"{seg:.3g}", f"{1e3 * dn.max():.3g}"]))


def main():
    if sys.argv[1] == "states":
        return states(sys.argv[2], sys.argv[3])
    if sys.argv[1] == "forces":
        return forces(sys.argv[2], sys.argv[3], sys.argv[4:])
    out, ref_name, runs = sys.argv[2], sys.argv[3], sys.argv[4:]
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
