#!/usr/bin/python3
"""The skin sensors' error against a reference run on the same physics (docs/choices.md,
"Sensors outside the solver"): with the tactile pathways off (neuro.g_alpha = neuro.g_no = 0)
the sensors between steps feed nothing, so runs that differ only in their sensor settings
move identically, bit for bit, and the difference of their Merkel outputs is the hold's own
error.

usage: touch_accuracy.py REF RUN [RUN...]

REF and each RUN are run folders (or results.h5 files) with the `touch` group. For each RUN:
whether its q is REF's bit for bit, and over every sample and point of `touch` the largest,
99.9th and 99th percentile and mean |x − x_ref| of the Merkel outputs. Exits 2 on unusable
input, 1 if a run's q differs from the reference's (the comparison would not be the hold's
error alone).
"""
import os
import sys

import h5py
import numpy as np


def fail(msg):
    print(f"touch_accuracy: {msg}", file=sys.stderr)
    sys.exit(2)


def load(path):
    f = os.path.join(path, "results.h5") if os.path.isdir(path) else path
    try:
        with h5py.File(f, "r") as h:
            if "touch" not in h or "q" not in h:
                fail(f"{f}: no touch or q group (output.touch.rate = 0?)")
            cols = [c.decode() if isinstance(c, bytes) else c for c in h["touch"].attrs["columns"]]
            merkel = [i for i, c in enumerate(cols) if c.startswith("merkel")]
            return h["q/data"][()], h["touch/data"][()][:, merkel]
    except OSError as e:
        fail(f"{f}: {e}")


def main():
    if len(sys.argv) < 3:
        fail("usage: touch_accuracy.py REF RUN [RUN...]")
    q_ref, x_ref = load(sys.argv[1])
    same_physics = True
    print("| run | q bit for bit | max abs error | 99.9 % | 99 % | mean |")
    print("|---|---|---|---|---|---|")
    for run in sys.argv[2:]:
        q, x = load(run)
        if x.shape != x_ref.shape:
            fail(f"{run}: touch is {x.shape}, the reference's {x_ref.shape}")
        same = q.shape == q_ref.shape and np.array_equal(q.view(np.uint64), q_ref.view(np.uint64))
        same_physics = same_physics and same
        e = np.abs(x - x_ref)
        print(f"| {run} | {'yes' if same else 'NO'} | {e.max():.3g} | {np.quantile(e, 0.999):.3g} | "
              f"{np.quantile(e, 0.99):.3g} | {e.mean():.3g} |")
    sys.exit(0 if same_physics else 1)


if __name__ == "__main__":
    main()
