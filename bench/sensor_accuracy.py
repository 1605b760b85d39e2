#!/usr/bin/python3
"""Accuracy and cost of the skin's sensors outside the solver (skin.sensors = between_steps)
against the sensors under CVODE's error control (skin.sensors = solver) and a tight reference.

usage: bench/sensor_accuracy.py FETALSIM SCENARIO [--duration 5] [--out DIR] [--set k=v]...

Runs the scenario with each configuration below, the sensors' output group sampled at 1 kHz,
and prints one markdown table: per configuration the steps and RHS evaluations per simulated
second, the CPU and wall time of the run (startup included), and the max abs error against the reference (solver mode at rtol 1e-10,
atol 1e-12) of the Merkel outputs x, of the IN outputs (computed from the sampled filter states
as the skin's signals are) and of the joint angles q, over the first second and over the whole
run. `--set` keys go to every run (e.g. the sensors-feed-nothing variant: neuro.g_alpha=0
neuro.g_no=0 learning.enabled=false, where the physics of every configuration is the same up
to its own tolerance and the sensor errors are the filters' own)."""

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time

import h5py
import numpy as np

# KS06 eq. 19 as in neuro/spinal_neuron.h: o = c1·w1 + c2·w2 + d·u, u = clip(x), clipped.
D = (58.0 / 33.0) ** 2
C1 = 1.0 - D
C2 = (58.0 * 58.0 / 33.0 - 116.0 * D) * 58.0 / (58.0 * 58.0)

CONFIGS = [
    ("reference: solver, rtol 1e-10, atol 1e-12", ["skin.sensors=solver", "solver.rtol=1e-10", "solver.atol=1e-12"]),
    ("solver, rtol 1e-6 (the scenario's)", ["skin.sensors=solver"]),
    ("between_steps, rtol 1e-6", ["skin.sensors=between_steps"]),
    ("between_steps, rtol 1e-6, one piece per step (sensor_refine 0)", ["skin.sensors=between_steps", "skin.sensor_refine=0"]),
    ("between_steps, rtol 1e-10, atol 1e-12", ["skin.sensors=between_steps", "solver.rtol=1e-10", "solver.atol=1e-12"]),
]


def load(path):
    with h5py.File(path, "r") as f:
        skin = f["skin/data"][()]
        q = f["q/data"][()]
        stats = f["solver/stats"][()][-1]
        t = f["skin/time"][()]
    x = skin[:, 0::3]
    w1, w2 = skin[:, 1::3], skin[:, 2::3]
    u = np.clip(x, 0, 1)
    y_in = np.clip(C1 * w1 + C2 * w2 + D * u, 0, 1)
    return {"t": t, "x": x, "in": y_in, "q": q, "steps": stats[1], "rhs": stats[2]}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("fetalsim")
    ap.add_argument("scenario")
    ap.add_argument("--duration", type=float, default=5.0)
    ap.add_argument("--out", default="")
    ap.add_argument("--set", action="append", default=[])
    a = ap.parse_args()
    out = a.out or tempfile.mkdtemp(prefix="sensor_accuracy_")
    runs = []
    for i, (label, sets) in enumerate(CONFIGS):
        d = os.path.join(out, "run%d" % i)
        cmd = [a.fetalsim, "run", a.scenario, "--out", d, "--duration", str(a.duration), "--quiet",
               "--set", "output.skin.rate=1000", "--set", "output.q.rate=1000",
               "--set", "output.checkpoint_interval=0"]
        for s in sets + a.set:
            cmd += ["--set", s]
        t0 = time.perf_counter()
        c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        wall = time.perf_counter() - t0
        cpu = (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)
        r = load(os.path.join(d, "results.h5"))
        r["label"], r["wall"], r["cpu"] = label, wall, cpu
        runs.append(r)
        print("ran: %s (%.1f s wall)" % (label, wall), file=sys.stderr)
    ref = runs[0]
    one = ref["t"] <= 1.0 + 1e-9
    print("| configuration | steps / s | RHS / s | CPU s (wall s) | max abs error x (1 s / %g s) | IN (1 s / %g s) | q rad (1 s / %g s) |"
          % (a.duration, a.duration, a.duration))
    print("|---|---|---|---|---|---|---|")
    for r in runs:
        errs = []
        for key in ("x", "in", "q"):
            e = np.abs(r[key] - ref[key])
            errs.append("%.2g / %.2g" % (e[one].max(), e.max()))
        print("| %s | %.0f | %.0f | %.1f (%.1f) | %s |" % (r["label"], r["steps"] / a.duration, r["rhs"] / a.duration, r["cpu"], r["wall"],
                                                   " | ".join(errs)))
    print("(scenario %s, %g s, extra keys: %s; outputs in %s)" % (a.scenario, a.duration, " ".join(a.set) or "none", out))


if __name__ == "__main__":
    main()
