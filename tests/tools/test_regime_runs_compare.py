#!/usr/bin/python3
"""Self-test of tools/regime_runs_compare.py on two small per-run tables whose means, seed
spread and ratios are known by hand; and its refusal (exit 2) of tables with fewer than two
runs in common or without the per-run columns.

Usage: test_regime_runs_compare.py path/to/regime_runs_compare.py
"""
import os
import subprocess
import sys
import tempfile

TOOL = sys.argv[1]
HEAD = "i_tonic,m2a,g_alpha,seed,t_end,mean_act,jerk_arm_l\n"


def run(a, b):
    with tempfile.TemporaryDirectory() as d:
        pa, pb = os.path.join(d, "a.csv"), os.path.join(d, "b.csv")
        open(pa, "w").write(a)
        open(pb, "w").write(b)
        return subprocess.run([sys.executable, TOOL, pa, pb, "--labels", "x", "y"], capture_output=True, text=True)


# Seeds 1-3 in A (mean_act 0.2, 0.3, 0.4: mean 0.3, SD 0.1), 1-3 and 4 in B (seed 4 unmatched,
# ignored; mean_act 0.25, 0.35, 0.45: mean 0.35, difference +0.05, ratio 0.5); jerk equal.
a = HEAD + "".join(f"1.3,on,0.04,{s},60,{v},10\n" for s, v in ((1, 0.2), (2, 0.3), (3, 0.4)))
b = HEAD + "".join(f"1.3,on,0.04,{s},60,{v},10\n" for s, v in ((1, 0.25), (2, 0.35), (3, 0.45), (4, 0.9)))
r = run(a, b)
assert r.returncode == 0, r.stderr
lines = r.stdout.splitlines()
assert lines[0] == "runs in both: 3 (seed 1, seed 2, seed 3)", lines[0]
row = {l.split("|")[1].strip(): [c.strip() for c in l.split("|")[2:-1]] for l in lines[3:]}
assert row["mean_act"] == ["0.3", "0.35", "+0.05", "0.1", "0.50"], row["mean_act"]
assert row["jerk_arm_l"] == ["10", "10", "+0", "0", "0.00"], row["jerk_arm_l"]
assert "t_end" not in row and "seed" not in row
# One run in common: no spread to compare with.
r = run(a, HEAD + "1.3,on,0.04,1,60,0.2,10\n")
assert r.returncode == 2 and "two or more" in r.stderr, (r.returncode, r.stderr)
# Not a per-run table.
r = run("a,b\n1,2\n", b)
assert r.returncode == 2 and "not a per-run table" in r.stderr, (r.returncode, r.stderr)
print("regime_runs_compare: means, spread, ratios and refusals as expected")
