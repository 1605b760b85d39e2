#!/usr/bin/env python3
"""Solver counters of a statistics study's run folders (DIR/runs.csv): steps and RHS
evaluations in all and per simulated second, into DIR/runs_solver.csv and on stdout.

usage: tools/study_runs_solver.py STUDY_DIR
"""
import csv
import sys

import h5py


def main():
    d = sys.argv[1]
    out = []
    with open(f"{d}/runs.csv") as f:
        for r in csv.DictReader(f):
            with h5py.File(f"{d}/{r['folder']}/results.h5", "r") as h:
                g = h["solver/stats"]
                cols = [c.decode() if isinstance(c, bytes) else str(c) for c in h["solver"].attrs["columns"]]
                last = dict(zip(cols, g[-1]))
            t = last["t"]
            out.append({"label": r["label"], "seed": r["seed"], "t": t, "wall_s": r["wall_s"],
                        "steps": int(last["steps"]), "rhs_evals": int(last["rhs_evals"]),
                        "steps_per_s": last["steps"] / t, "rhs_per_s": last["rhs_evals"] / t})
    with open(f"{d}/runs_solver.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(out[0].keys()))
        w.writeheader()
        w.writerows(out)
    for o in out:
        print(f"{o['label']:28s} seed {o['seed']}: {o['steps_per_s']:8.1f} steps/s {o['rhs_per_s']:8.1f} RHS/s  wall {float(o['wall_s']):.1f} s")


if __name__ == "__main__":
    main()
