#!/usr/bin/python3
"""Draw the fetal tactile layouts on the body (as M10 Fig. 6) from the model files, and print the
counts per segment and region with the regions' areas (the tables of docs/fetal_body.md).

For each layout it runs `fetalsim info` on a scenario naming the model file, with --skin-obj and
--points (the skins and points in the straight posture, every joint at zero, where every part of
the body is in view; and the initial posture for a second figure), then draws the skins in grey
and the points coloured by region, front and back views.

usage: plot_fetal_layout.py FETALSIM OUT_DIR [MODEL_DIR]
  writes OUT_DIR/fetal_tpd.png, fetal_uniform.png, fetal_tpd_initial.png, and prints the tables.
"""
import collections
import csv
import os
import subprocess
import sys
import tempfile

import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

fetalsim, out_dir = sys.argv[1], sys.argv[2]
model_dir = sys.argv[3] if len(sys.argv) > 3 else os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "models", "fetus")
os.makedirs(out_dir, exist_ok=True)

REGION_COLOURS = {
    "face": "#d62728", "scalp": "#ff9896", "neck": "#8c564b", "chest": "#1f77b4", "belly": "#17becf", "back": "#7f7f7f",
    "buttock": "#bcbd22", "shoulder": "#9467bd", "upper_arm": "#2ca02c", "forearm": "#98df8a", "palm": "#ff7f0e",
    "back_of_hand": "#ffbb78", "thigh": "#e377c2", "shank": "#f7b6d2", "sole": "#393b79", "top_of_foot": "#6b6ecf",
}


def dump(model, straight):
    """The skins (OBJ, ground frame) and the points (CSV) of a model file, via fetalsim info."""
    tmp = tempfile.mkdtemp(prefix="fetal_layout_")
    scen = os.path.join(tmp, "s.toml")
    with open(scen, "w") as f:
        f.write('[model]\nfile = "%s"\n' % os.path.abspath(model))
    obj, pts = os.path.join(tmp, "skin.obj"), os.path.join(tmp, "points.csv")
    cmd = [fetalsim, "info", scen, "--skin-obj", obj, "--points", pts] + (["--straight"] if straight else [])
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    verts, faces, groups, group = [], [], [], None
    for line in open(obj):
        if line.startswith("v "):
            verts.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("g "):
            group = line.split()[1]
        elif line.startswith("f "):
            faces.append([int(x) - 1 for x in line.split()[1:4]])
            groups.append(group)
    points = list(csv.DictReader(open(pts)))
    verts, faces = np.array(verts), np.array(faces)
    # Each point's outward normal: its face (numbered within its segment's skin; the OBJ lists
    # the skins in order, so a segment's faces start where its first group does).
    first = {}
    for k, g in enumerate(groups):
        first.setdefault(g.split(".", 1)[0], k)
    n = np.cross(verts[faces[:, 1]] - verts[faces[:, 0]], verts[faces[:, 2]] - verts[faces[:, 0]])
    n /= np.linalg.norm(n, axis=1)[:, None]
    for p in points:
        p["normal"] = n[first[p["segment"]] + int(p["face"])]
    return verts, faces, groups, points


def areas(verts, faces, groups):
    a = np.linalg.norm(np.cross(verts[faces[:, 1]] - verts[faces[:, 0]], verts[faces[:, 2]] - verts[faces[:, 0]]), axis=1) / 2
    out = collections.defaultdict(float)
    count = collections.Counter()
    for g, x in zip(groups, a):
        out[g] += x
        count[g] += 1
    return out, count


def draw(verts, faces, points, title, path, views=((10, 90, "front"), (10, -90, "back"), (10, 180, "left side"))):
    fig = plt.figure(figsize=(3.8 * len(views), 6.4))
    P = np.array([[float(p["X"]), float(p["Y"]), float(p["Z"])] for p in points]) * 100
    colours = [REGION_COLOURS.get(p["region"], "k") for p in points]
    V = verts * 100
    lo, hi = V.min(axis=0), V.max(axis=0)
    centre, half = (lo + hi) / 2, (hi - lo).max() / 2
    for k, (elev, azim, name) in enumerate(views):
        ax = fig.add_subplot(1, len(views), k + 1, projection="3d")
        ax.add_collection3d(Poly3DCollection(V[faces], facecolor=(0.8, 0.8, 0.8, 0.22), edgecolor="none"))
        # Only the points whose face looks towards the viewer (matplotlib has no depth buffer:
        # the far side's points would show through the body), the nearer ones drawn last.
        view = np.array([np.cos(np.radians(elev)) * np.cos(np.radians(azim)), np.cos(np.radians(elev)) * np.sin(np.radians(azim)),
                         np.sin(np.radians(elev))])
        facing = np.array([p["normal"] @ view > 0 for p in points])
        order = [i for i in np.argsort(P @ view) if facing[i]]
        ax.scatter(P[order, 0], P[order, 1], P[order, 2], s=3, c=[colours[i] for i in order], depthshade=False)
        ax.view_init(elev=elev, azim=azim)
        for setl, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre):
            setl(c - half, c + half)
        ax.set_box_aspect((1, 1, 1), zoom=1.45)
        ax.set_axis_off()
        ax.set_title(name, fontsize=9)
    handles = [plt.Line2D([], [], marker="o", ls="", color=c, label=r.replace("_", " ")) for r, c in REGION_COLOURS.items()
               if any(p["region"] == r for p in points)]
    fig.legend(handles=handles, loc="lower center", ncol=8, fontsize=7, frameon=False)
    fig.suptitle(title, fontsize=10)
    fig.subplots_adjust(left=0, right=1, top=0.92, bottom=0.1, wspace=0)
    fig.savefig(path, dpi=130)
    plt.close(fig)


def table(points, area, faces_per_group, title):
    seg_regions = collections.OrderedDict()
    for g in area:
        seg, reg = g.split(".", 1)
        seg_regions.setdefault(seg, []).append(reg)
    n = collections.Counter((p["segment"], p["region"]) for p in points)
    print(f"\n{title}\n")
    print("| segment | region | area [cm²] | skin faces | points | points/cm² |")
    print("|---|---|---|---|---|---|")
    total_points, total_area = 0, 0.0
    for seg, regs in seg_regions.items():
        for reg in regs:
            a = area[f"{seg}.{reg}"] * 1e4
            c = n[(seg, reg)]
            total_points += c
            total_area += a
            print(f"| {seg} | {reg} | {a:.2f} | {faces_per_group[f'{seg}.{reg}']} | {c} | {c / a:.2f} |")
        st = sum(n[(seg, r)] for r in regs)
        print(f"| **{seg}** | | {sum(area[f'{seg}.{r}'] for r in regs) * 1e4:.2f} | | **{st}** | |")
    print(f"| **total** | | {total_area:.2f} | {sum(faces_per_group.values())} | **{total_points}** | {total_points / total_area:.2f} |")


for name in ("tpd", "uniform"):
    model = os.path.join(model_dir, name + ".toml")
    verts, faces, groups, points = dump(model, straight=True)
    area, nfaces = areas(verts, faces, groups)
    label = {"tpd": "TPD layout (M10 Fig. 6): %d points", "uniform": "uniform layout: %d points"}[name] % len(points)
    draw(verts, faces, points, label + ", straight posture", os.path.join(out_dir, f"fetal_{name}.png"))
    table(points, area, nfaces, f"{name}.toml: {len(points)} points")
    if name == "tpd":
        verts, faces, groups, points = dump(model, straight=False)
        draw(verts, faces, points, label + ", initial posture (in the uterus)", os.path.join(out_dir, "fetal_tpd_initial.png"),
             views=((10, 90, "front"), (10, 0, "right side"), (60, 45, "from above")))
