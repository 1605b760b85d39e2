#!/usr/bin/env python3
"""Compare two sets of the regime map's runs, seed by seed (docs/results/fetal_regime_map.md).

usage: regime_runs_compare.py A.csv B.csv [--labels A B]

A and B are per-run tables of tools/fetal_regime_map.py (its --csv) of the same cells and seeds
run two ways (e.g. two tolerances). For every measure, over the runs present in both (matched
by I_tonic, reading, gains and seed): the mean over seeds in A and in B, their difference, the
seed-to-seed standard deviation in A (the spread a change must stay inside) and the ratio of
the difference to it. Prints a Markdown table; exits 2 on unusable input.
"""
import argparse
import csv
import math
import sys

KEYS = ("i_tonic", "m2a", "g_alpha", "seed")
SKIP = KEYS + ("t_end",)


def fail(msg):
    print(f"regime_runs_compare: {msg}", file=sys.stderr)
    sys.exit(2)


def read(path):
    try:
        with open(path, newline="") as fh:
            rows = list(csv.DictReader(fh))
    except OSError as e:
        fail(f"{path}: {e.strerror}")
    if not rows or any(k not in rows[0] for k in KEYS):
        fail(f"{path}: not a per-run table of fetal_regime_map.py (needs columns {', '.join(KEYS)})")
    return {tuple(r[k] for k in KEYS): r for r in rows}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--labels", nargs=2, default=("A", "B"))
    args = ap.parse_args()
    a, b = read(args.a), read(args.b)
    common = sorted(set(a) & set(b))
    if len(common) < 2:
        fail(f"{len(common)} run(s) in both tables; the seed spread needs two or more")
    measures = [c for c in next(iter(a.values())) if c not in SKIP and c in next(iter(b.values()))]
    la, lb = args.labels
    print(f"runs in both: {len(common)} ({', '.join('seed ' + k[3] for k in common)})")
    print(f"| measure | mean {la} | mean {lb} | difference | seed SD ({la}) | difference / SD |")
    print("|---|---|---|---|---|---|")
    for m in measures:
        try:
            xa = [float(a[k][m]) for k in common]
            xb = [float(b[k][m]) for k in common]
        except ValueError:
            continue
        if any(math.isnan(v) for v in xa + xb):
            continue
        ma, mb = sum(xa) / len(xa), sum(xb) / len(xb)
        sd = math.sqrt(sum((v - ma) ** 2 for v in xa) / (len(xa) - 1))
        ratio = abs(mb - ma) / sd if sd > 0 else (0.0 if mb == ma else math.inf)
        print(f"| {m} | {ma:.4g} | {mb:.4g} | {mb - ma:+.3g} | {sd:.3g} | {ratio:.2f} |")


if __name__ == "__main__":
    main()
