#!/usr/bin/python3
"""Analysis of bench/chain_vs_mujoco.sh's raw lines (prints figures; not a test).

usage: chain_vs_mujoco.py RAW OUT_DIR

RAW has one line per run: method label, grid value (rtol, dt, or a configuration's own key),
and the benchmark's output line of key=value words (px py pz wall, and steps, rhs).
Writes OUT_DIR/chain_vs_mujoco.csv (method, param, error_m, wall_s, cpu_s, steps, rhs),
OUT_DIR/chain_vs_mujoco.png (error against wall time and against CPU time, log-log, one line
per method) and OUT_DIR/chain_vs_mujoco_levels.txt (the tables printed at the end). The
thread's CPU time is reported beside the wall time because on a loaded machine the wall time
also counts the time the process waited for a core.
"""
import csv
import math
import os
import sys

LEVELS = [1e-4, 1e-5, 1e-6, 1e-7]


def parse(path):
    rows = []
    with open(path) as f:
        for line in f:
            method, param, out = line.rstrip("\n").split("\t")
            kv = dict(w.split("=", 1) for w in out.split()[1:] if "=" in w)
            rows.append({"method": method, "param": float(param), "p": [float(kv["px"]), float(kv["py"]), float(kv["pz"])],
                         "wall": float(kv["wall"]), "cpu": float(kv["cpu"]), "steps": int(kv["steps"]), "rhs": int(kv.get("rhs", 0) or 0)})
    return rows


def dist(a, b):
    return math.sqrt(sum((x - y) ** 2 for x, y in zip(a, b)))


def time_at(points, level):
    """Wall time at which a method's curve (points in grid order, loosest first: (error, wall))
    first reaches `level`: log-log interpolation on the first segment that crosses it. None if
    the curve never gets that low; the loosest point's time if it is already below."""
    if not points:
        return None
    if points[0][0] <= level:
        return points[0][1]
    for (e0, w0), (e1, w1) in zip(points, points[1:]):
        if e0 >= level >= e1 and e1 > 0:
            if e0 == e1:
                return w1
            s = (math.log(level) - math.log(e0)) / (math.log(e1) - math.log(e0))
            return math.exp(math.log(w0) + s * (math.log(w1) - math.log(w0)))
    return None


def main():
    raw, out = sys.argv[1], sys.argv[2]
    rows = parse(raw)
    ref = {r["param"]: r for r in rows if r["method"] == "reference"}
    tight = ref[min(ref)]
    loose = ref[max(ref)]
    p_ref = tight["p"]
    report = []

    def say(s=""):
        print(s)
        report.append(s)

    say("reference: fetalsim Adams rtol %g: p(T) = (%.12f, %.12f, %.12f) m" % (min(ref), *p_ref))
    say("  |p(rtol %g) - p(rtol %g)| = %.2e m (the reference's uncertainty)" % (max(ref), min(ref), dist(loose["p"], p_ref)))
    fine = sorted((r for r in rows if r["method"] == "mujoco_fine"), key=lambda r: -r["param"])
    if len(fine) == 2:
        h, h2 = fine
        # RK4 on quaternion joints converges at second order in MuJoCo 2.2 (docs/mjcf.md): p(h/2) + (p(h/2) - p(h))/3.
        ext = [b + (b - a) / 3.0 for a, b in zip(h["p"], h2["p"])]
        say("equivalence at T: |MuJoCo RK4 dt %g - reference| = %.2e m, dt %g: %.2e m, extrapolated: %.2e m"
            % (h["param"], dist(h["p"], p_ref), h2["param"], dist(h2["p"], p_ref), dist(ext, p_ref)))
        say("  MuJoCo dt %g vs %g: %.2e m (ratio to the next halving gives the order)" % (h["param"], h2["param"], dist(h["p"], h2["p"])))

    methods = []
    for r in rows:
        if r["method"] not in ("reference", "mujoco_fine") and r["method"] not in methods:
            methods.append(r["method"])
    curves = {}
    with open(os.path.join(out, "chain_vs_mujoco.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["method", "param", "error_m", "wall_s", "cpu_s", "steps", "rhs"])
        for m in methods:
            pts = [r for r in rows if r["method"] == m]
            pts.sort(key=lambda r: -r["param"])  # loosest first (larger rtol, larger dt)
            curves[m] = [(dist(r["p"], p_ref), r["wall"], r["cpu"]) for r in pts]
            for r, (e, wall, cpu) in zip(pts, curves[m]):
                w.writerow([m, "%g" % r["param"], "%.6e" % e, "%.6e" % wall, "%.6e" % cpu, r["steps"], r["rhs"]])

    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, axes = plt.subplots(1, 2, figsize=(12, 5), sharey=True)
        for ax, col, name in ((axes[0], 1, "wall time"), (axes[1], 2, "CPU time")):
            for m in methods:
                e = [max(x[0], 1e-16) for x in curves[m]]
                t = [x[col] for x in curves[m]]
                ax.loglog(t, e, "o-" if m != "mujoco_rk4" else "s--", label=m, ms=4)
            for lv in LEVELS:
                ax.axhline(lv, color="0.8", lw=0.7, zorder=0)
            ax.set_xlabel(name + " of the run (s, min over repeats)")
            ax.grid(True, which="major", alpha=0.3)
            ax.set_title("passive 5-segment chain: error against " + name)
        axes[0].set_ylabel("end-site error at T (m)")
        axes[0].legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(os.path.join(out, "chain_vs_mujoco.png"), dpi=120)
    except ImportError:
        say("(matplotlib not found: no figure)")

    fetal = [m for m in methods if m != "mujoco_rk4"]
    for col, name in ((1, "wall time"), (2, "CPU time")):
        say()
        say(name + " (ms) to reach each end-point error (log-log interpolation along each curve; - = not reached)")
        say("%-10s %12s " % ("error (m)", "mujoco_rk4") + " ".join("%12s" % m for m in fetal) +
            " %13s %12s %8s" % ("fetalsim best", "best is", "ratio"))
        for lv in LEVELS:
            tm = time_at([(x[0], x[col]) for x in curves.get("mujoco_rk4", [])], lv)
            tf = {m: time_at([(x[0], x[col]) for x in curves[m]], lv) for m in fetal}
            have = {m: t for m, t in tf.items() if t is not None}
            best = min(have, key=have.get) if have else None
            fmt = lambda t: "%12.3f" % (1e3 * t) if t is not None else "%12s" % "-"
            ratio = "%8.3f" % (have[best] / tm) if best and tm else "%8s" % "-"
            say("%-10g %s " % (lv, fmt(tm)) + " ".join(fmt(tf[m]) for m in fetal) +
                " %13s %12s %s" % (fmt(have[best]).strip() if best else "-", best or "-", ratio))
        say("ratio = fetalsim's best / MuJoCo RK4 (below 1: fetalsim faster)")
    with open(os.path.join(out, "chain_vs_mujoco_levels.txt"), "w") as f:
        f.write("\n".join(report) + "\n")


if __name__ == "__main__":
    main()
