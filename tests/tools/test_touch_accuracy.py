#!/usr/bin/python3
"""Self-test of tools/touch_accuracy.py on small results files whose errors are known: a run
with the reference's q and Merkel outputs off by known amounts, one whose q differs (exit 1),
and a file without the touch group (exit 2).

Usage: test_touch_accuracy.py path/to/touch_accuracy.py
"""
import os
import subprocess
import sys
import tempfile

import h5py
import numpy as np

TOOL = sys.argv[1]


def write(path, q, x):
    with h5py.File(path, "w") as f:
        f["q/data"] = q
        p = np.zeros_like(x)
        t = f.create_group("touch")
        t["data"] = np.hstack([p, x])
        n = x.shape[1]
        t.attrs["columns"] = [f"p{i}".encode() for i in range(n)] + [f"merkel{i}".encode() for i in range(n)]


rng = np.random.default_rng(3)
q = rng.normal(size=(200, 4))
x = rng.uniform(size=(200, 10))
with tempfile.TemporaryDirectory() as d:
    ref, run, moved, bare = (os.path.join(d, n) for n in ("ref.h5", "run.h5", "moved.h5", "bare.h5"))
    write(ref, q, x)
    e = np.zeros_like(x)
    e[10, 3] = 0.02      # the largest error
    e[:, 5] = 1e-4       # one point off everywhere: 200 of 2,000 values
    write(run, q, x + e)
    write(moved, q + 1e-12, x)
    with h5py.File(bare, "w") as f:
        f["q/data"] = q
    r = subprocess.run([sys.executable, TOOL, ref, run], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    cells = [c.strip() for c in r.stdout.splitlines()[2].split("|")[1:-1]]
    assert cells[1] == "yes" and cells[2] == "0.02", cells
    assert cells[3] == "0.0001" and cells[4] == "0.0001", cells  # 10 % of the values are 1e-4
    assert abs(float(cells[5]) - (0.02 + 200 * 1e-4) / 2000) < 1e-9, cells
    r = subprocess.run([sys.executable, TOOL, ref, moved], capture_output=True, text=True)
    assert r.returncode == 1 and "| NO |" in r.stdout, (r.returncode, r.stdout)
    r = subprocess.run([sys.executable, TOOL, ref, bare], capture_output=True, text=True)
    assert r.returncode == 2 and "no touch" in r.stderr, (r.returncode, r.stderr)
print("touch_accuracy: errors, the physics check and refusals as expected")
