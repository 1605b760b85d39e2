#!/usr/bin/env python3
"""The table docs/integrators.md gives from a `fetalsim study integrators` folder: for each
method family and error level, the cheapest run (wall time, RHS evaluations, steps) whose error
in one observable is at most that level, and the tolerance it ran at.

usage: tools/study_table.py STUDY_DIR [--observable err_sites_m] [--levels 1e-4,1e-5,1e-6,1e-7]
"""
import argparse
import csv
import math
import sys


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dir")
    ap.add_argument("--observable", default="err_sites_m")
    ap.add_argument("--levels", default="1e-4,1e-5,1e-6,1e-7")
    a = ap.parse_args()
    levels = [float(x) for x in a.levels.split(",")]
    with open(f"{a.dir}/study.csv") as f:
        rows = [r for r in csv.DictReader(line for line in f if not line.startswith("#"))]
    runs = [r for r in rows if not r["label"].startswith("reference")]
    if a.observable not in rows[0]:
        sys.exit(f"study_table: no column '{a.observable}' in {a.dir}/study.csv")
    fams = []
    for r in runs:
        if r["family"] not in fams:
            fams.append(r["family"])
    print(f"observable {a.observable}; per family and level: the cheapest run with error <= level "
          f"(wall s / RHS evaluations / tolerance); '-' none reached it")
    print("| family | " + " | ".join(f"{l:g}" for l in levels) + " |")
    print("|---|" + "---|" * len(levels))
    for fam in fams:
        cells = []
        for l in levels:
            ok = [r for r in runs if r["family"] == fam and r["status"] == "ok" and r[a.observable] not in ("", "nan")
                  and float(r[a.observable]) <= l]
            if not ok:
                cells.append("-")
                continue
            best = min(ok, key=lambda r: float(r["wall_s"]))
            tol = f"h {float(best['fixed_step']):g}" if best["fixed_step"] else f"rtol {float(best['rtol']):g}" if best["rtol"] else ""
            cells.append(f"{float(best['wall_s']):.3f} s / {int(best['rhs_evals'])} / {tol}")
        print(f"| {fam} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
