"""Figures of a run of a many-segment body (the fetus, issue 9), for `fetalsim analyze`:

  posture.png       the body at chosen times (--times, default four times over the run):
                    side view (y-z) and front view (x-z) of every segment's skin, placed by the
                    stored segment poses (group `poses`) nearest to each time, with the uterus.
  contact_map.png   which skins had contact: each segment's skin coloured by the largest wall
                    and self-contact force on it over the run (group segment_forces_windows, or
                    segment_forces), and, if the model has tactile points, the points (in the
                    first posture) coloured by their largest pressure and mean Merkel output
                    (group touch_windows).
  tactile.png       time series: wall and self-contact force, wall and hand-face contact
                    (group contact), per-window fractions (contact_windows), and the mean Merkel
                    output per segment and region (touch_regions) when the model has points.
  contact_windows.csv  the per-window reducers as a table.
  movement.png      a body with muscles (the alive fetus): per limb (arms, legs; then trunk and
                    head) each joint's rotation away from its initial orientation over time (deg;
                    a ball joint's quaternion angle, a hinge's angle; group q), the mean
                    activation per muscle group (muscles, with the groups of model/muscles) and
                    the oscillators' mean output y_NO (circuit).

Only what the run stored is drawn; a panel whose group is absent says so.
"""
import csv
import os

import h5py
import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import PolyCollection  # noqa: E402


def columns(group):
    return [c.decode() if isinstance(c, bytes) else str(c) for c in group.attrs["columns"]]


def labels(ds):
    return [c.decode() if isinstance(c, bytes) else str(c) for c in ds.attrs["labels"]]


def is_body_run(f):
    """A run of a body with many segments and stored skins and poses."""
    return "poses" in f and "model" in f and "skin_vertices" in f["model"] and len(f["model/segments"]) >= 5


def quat_to_R(q):
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


class Body:
    def __init__(self, f):
        self.names = labels(f["model/segments"])
        sv = f["model/skin_vertices"][:]
        sf = f["model/skin_faces"][:]
        self.v_seg = sv[:, 0].astype(int)
        self.v_B = sv[:, 1:4]
        self.f_seg = sf[:, 0].astype(int)
        self.tri = sf[:, 1:4].astype(int)
        pg = f["poses"]
        self.t = pg["time"][:]
        self.poses = pg["data"][:]
        self.radius = None

    def pose_index(self, t):
        return int(np.argmin(np.abs(self.t - t)))

    def world_vertices(self, k):
        """Every skin vertex in ground at pose sample k."""
        row = self.poses[k]
        out = np.empty_like(self.v_B)
        for s in np.unique(self.v_seg):
            sel = self.v_seg == s
            p = row[7 * s: 7 * s + 3]
            R = quat_to_R(row[7 * s + 3: 7 * s + 7])
            out[sel] = self.v_B[sel] @ R.T + p
        return out

    def world_points(self, seg, p_B, k):
        row = self.poses[k]
        out = np.empty_like(p_B)
        for s in np.unique(seg):
            sel = seg == s
            R = quat_to_R(row[7 * s + 3: 7 * s + 7])
            out[sel] = p_B[sel] @ R.T + row[7 * s: 7 * s + 3]
        return out


def draw_skin(ax, V, tri, values, view, cmap, vmin=0.0, vmax=1.0, alpha=1.0):
    """Triangles projected on the plane of axes view = (i, j), depth along the third axis,
    drawn back to front and shaded by how much they face the viewer."""
    i, j = view
    k = 3 - i - j
    P = V[tri]  # (F, 3, 3)
    n = np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0])
    nn = np.linalg.norm(n, axis=1)
    nn[nn == 0] = 1
    facing = np.abs(n[:, k]) / nn
    depth = P[:, :, k].mean(axis=1)
    # the viewer looks along -k for the side view (x toward the viewer: left side) and -y for the front
    order = np.argsort(depth)
    cm = plt.get_cmap(cmap)
    c = cm(np.clip((values - vmin) / max(vmax - vmin, 1e-30), 0, 1))
    c[:, :3] *= (0.45 + 0.55 * facing)[:, None]
    c[:, 3] = alpha
    poly = PolyCollection(P[order][:, :, [i, j]], facecolors=c[order], edgecolors="none")
    ax.add_collection(poly)


def setup_axes(ax, view, radius, title):
    names = "xyz"
    ax.set_aspect("equal")
    r = radius if radius else 0.08
    ax.set_xlim(-1.05 * r, 1.05 * r)
    ax.set_ylim(-1.05 * r, 1.05 * r)
    ax.add_patch(plt.Circle((0, 0), r, fill=False, color="0.5", lw=0.8, ls="--"))
    ax.set_xlabel(f"{names[view[0]]} [m]", fontsize=7)
    ax.set_ylabel(f"{names[view[1]]} [m]", fontsize=7)
    ax.tick_params(labelsize=6)
    ax.set_title(title, fontsize=8)


def uterus_radius(f):
    """The uterus radius stored with the model (/model/uterus), or None."""
    if "model" in f and "uterus" in f["model"]:
        return float(f["model/uterus"][0, 0])
    return None


def posture(run_dir, f, body, times, out, name):
    if times is None or len(times) == 0:
        t_end = body.t[-1]
        times = list(np.linspace(0.0, t_end, 4))
    r = uterus_radius(f) or 0.075
    seg_colour = (body.f_seg % 10) / 9.0
    fig, axs = plt.subplots(2, len(times), figsize=(3.0 * len(times), 6.0), squeeze=False)
    for c, t in enumerate(times):
        k = body.pose_index(t)
        V = body.world_vertices(k)
        for row, view in enumerate([(1, 2), (0, 2)]):
            ax = axs[row][c]
            draw_skin(ax, V, body.tri, seg_colour, view, "tab10")
            setup_axes(ax, view, r, f"t = {body.t[k]:.2f} s, {'side (y-z)' if row == 0 else 'front (x-z)'}")
    fig.suptitle(f"{name}: posture", fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "posture.png"), dpi=110)
    plt.close(fig)


def segment_maxima(f, body):
    """Largest wall and self-contact force per segment over the run (N), by segment index."""
    nseg = len(body.names)
    wall = np.zeros(nseg)
    self_ = np.zeros(nseg)
    src = None
    if "segment_forces_windows" in f and len(f["segment_forces_windows/time"]) > 0:
        g = f["segment_forces_windows"]
        cols = columns(g)
        data = g["data"][:]
        src = "segment_forces_windows"
        for ci, cname in enumerate(cols):
            seg, what = cname.split(".", 1)
            if seg in body.names and what in ("wall_max", "self_max"):
                (wall if what == "wall_max" else self_)[body.names.index(seg)] = data[:, ci].max()
    elif "segment_forces" in f and len(f["segment_forces/time"]) > 0:
        g = f["segment_forces"]
        cols = columns(g)
        data = g["data"][:]
        src = "segment_forces"
        for ci, cname in enumerate(cols):
            seg, what = cname.split(".", 1)
            if seg in body.names:
                (wall if what == "wall" else self_)[body.names.index(seg)] = data[:, ci].max()
    return wall, self_, src


def contact_map(run_dir, f, body, out, name):
    wall, self_, src = segment_maxima(f, body)
    have_points = "touch_windows" in f and len(f["touch_windows/time"]) > 0 and "tactile_points" in f["model"]
    ncol = 4 if have_points else 2
    fig, axs = plt.subplots(1, ncol, figsize=(3.3 * ncol, 3.6), squeeze=False)
    axs = axs[0]
    r = uterus_radius(f) or 0.075
    V = body.world_vertices(0)
    for a, (vals, label) in enumerate([(wall, "wall force"), (self_, "self-contact force")]):
        vmax = vals.max()
        if vmax > 0:
            # Log colours over three decades below the largest: a violent start (the wall
            # pushing the head in) must not hide the light contacts.
            lo = vmax * 1e-3
            face_vals = np.log10(np.maximum(vals[body.f_seg], lo))
            draw_skin(axs[a], V, body.tri, face_vals, (1, 2), "YlOrRd", np.log10(lo), np.log10(vmax))
            sm = plt.cm.ScalarMappable(cmap="YlOrRd", norm=matplotlib.colors.LogNorm(lo, vmax))
            fig.colorbar(sm, ax=axs[a], shrink=0.7, label="N").ax.tick_params(labelsize=6)
            what = f"max {vmax:.3g} N"
        else:
            draw_skin(axs[a], V, body.tri, np.zeros(len(body.tri)), (1, 2), "Greys", 0, 4)
            what = "none"
        setup_axes(axs[a], (1, 2), r, f"largest {label} per segment\n({what}; {src or 'not stored'})")
    if have_points:
        tp = f["model/tactile_points"][:]
        g = f["touch_windows"]
        data = g["data"][:]
        K = tp.shape[0]
        pmax = data[:, :K].max(axis=0)
        mmean = data[:, K:].mean(axis=0)
        P = body.world_points(tp[:, 6].astype(int), tp[:, 0:3], 0)
        for a, (vals, label, cmap) in enumerate([(pmax, "largest pressure [Pa]", "plasma"), (mmean, "mean Merkel output", "viridis")]):
            ax = axs[2 + a]
            draw_skin(ax, V, body.tri, np.zeros(len(body.tri)), (1, 2), "Greys", 0, 4, alpha=0.25)
            order = np.argsort(P[:, 0])
            sc = ax.scatter(P[order, 1], P[order, 2], c=vals[order], s=3, cmap=cmap)
            setup_axes(ax, (1, 2), r, f"tactile points: {label}")
            fig.colorbar(sc, ax=ax, shrink=0.7).ax.tick_params(labelsize=6)
    fig.suptitle(f"{name}: contact map over the run (first posture, side view)", fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "contact_map.png"), dpi=110)
    plt.close(fig)


def tactile(f, out, name):
    panels = []
    if "contact" in f and len(f["contact/time"]) > 0:
        panels.append("contact")
        panels.append("contact_flags")
    if "contact_windows" in f and len(f["contact_windows/time"]) > 0:
        panels.append("contact_windows")
    if "touch_regions" in f and len(f["touch_regions/time"]) > 0:
        panels.append("touch_regions")
    if not panels:
        panels.append("none")
    fig, axs = plt.subplots(len(panels), 1, figsize=(9, 2.2 * len(panels)), squeeze=False, sharex=True)
    for ax, p in zip(axs[:, 0], panels):
        if p == "contact":
            g = f["contact"]
            t, d, cols = g["time"][:], g["data"][:], columns(g)
            for c in ("wall_force", "self_force"):
                ax.plot(t, d[:, cols.index(c)], lw=0.8, label=c)
            for ci, c in enumerate(cols):
                if c.endswith("_force") and c.startswith("hfc_"):
                    ax.plot(t, d[:, ci], lw=0.8, label=c)
            ax.set_ylabel("force [N]", fontsize=7)
        elif p == "contact_flags":
            g = f["contact"]
            t, d, cols = g["time"][:], g["data"][:], columns(g)
            flags = [c for c in cols if c == "wall_contact" or (c.startswith("hfc_") and not c.endswith("_force"))]
            for k, c in enumerate(flags):
                ax.step(t, d[:, cols.index(c)] * 0.8 + k, where="post", lw=0.8, label=c)
            ax.set_yticks(range(len(flags)))
            ax.set_yticklabels(flags, fontsize=6)
            ax.set_ylabel("contact", fontsize=7)
        elif p == "contact_windows":
            g = f["contact_windows"]
            t, d, cols = g["time"][:], g["data"][:], columns(g)
            w = g.attrs["window_s"]
            k = 0
            for ci, c in enumerate(cols):
                if c.endswith("_fraction"):
                    # one horizontal bar per window, [end - window, end]
                    ax.hlines(d[:, ci], t - w, t, lw=1.6, color=f"C{k}", label=c)
                    k += 1
            ax.set_ylabel(f"fraction per {w:g} s", fontsize=7)
            ax.set_ylim(-0.05, 1.05)
        elif p == "touch_regions":
            g = f["touch_regions"]
            t, d, cols = g["time"][:], g["data"][:], columns(g)
            for ci, c in enumerate(cols):
                if c.endswith(".merkel_mean"):
                    ax.plot(t, d[:, ci], lw=0.7, label=c[: -len(".merkel_mean")])
            ax.set_ylabel("mean Merkel output", fontsize=7)
        else:
            ax.text(0.5, 0.5, "no contact or tactile groups stored", ha="center", transform=ax.transAxes)
        if p != "none" and ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=5, ncol=4, loc="upper right")
        ax.tick_params(labelsize=6)
    axs[-1, 0].set_xlabel("time [s]", fontsize=7)
    axs[0, 0].set_title(f"{name}: contact and touch", fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "tactile.png"), dpi=110)
    plt.close(fig)


LIMB_PANELS = [
    ("left arm", ["upper_arm_left", "forearm_left", "hand_left"]),
    ("right arm", ["upper_arm_right", "forearm_right", "hand_right"]),
    ("left leg", ["thigh_left", "shank_left", "foot_left"]),
    ("right leg", ["thigh_right", "shank_right", "foot_right"]),
    ("trunk and head", ["chest", "hip", "neck", "head"]),
]


def joint_rotation_deg(q, cols, seg):
    """A joint's rotation away from its first sample over time (deg), or None."""
    if seg + ".qw" in cols:
        Q = q[:, [cols.index(seg + k) for k in (".qw", ".qx", ".qy", ".qz")]]
        Q = Q / np.linalg.norm(Q, axis=1, keepdims=True)
        return np.degrees(2 * np.arccos(np.clip(np.abs(Q @ Q[0]), 0, 1)))
    k = [i for i, c in enumerate(cols) if c.startswith(seg + ".")]
    if not k:
        return None
    return np.degrees(np.abs(q[:, k] - q[0, k]).max(axis=1))


def movement(f, out, name):
    if "muscles" not in f or "q" not in f or len(f["q/time"]) == 0:
        return
    mcols = columns(f["muscles"])
    act = [i for i, c in enumerate(mcols) if c.endswith(".activation")]
    if not act:
        return
    fig, axs = plt.subplots(len(LIMB_PANELS) + 2, 1, figsize=(9, 1.9 * (len(LIMB_PANELS) + 2)), sharex=True)
    tq, q, qcols = f["q/time"][:], f["q/data"][:], columns(f["q"])
    for ax, (title, segs) in zip(axs, LIMB_PANELS):
        for seg in segs:
            r = joint_rotation_deg(q, qcols, seg)
            if r is not None:
                ax.plot(tq, r, lw=0.8, label=seg)
        ax.set_ylabel(f"{title}\n[deg]", fontsize=7)
        ax.legend(fontsize=5, ncol=4, loc="upper left")
    ax = axs[len(LIMB_PANELS)]
    tm, m = f["muscles/time"][:], f["muscles/data"][:]
    a = m[:, act]
    table = f["model/muscles"]
    tcols = columns(table)
    if "group" in tcols and "labels" in table.attrs:
        gi = table[:, tcols.index("group")].astype(int)
        for k, g in enumerate(labels(table)):
            sel = gi == k
            if sel.any():
                ax.plot(tm, a[:, sel].mean(axis=1), lw=0.8, label=f"{g or 'muscles'} ({sel.sum()})")
    else:
        ax.plot(tm, a.mean(axis=1), lw=0.8, label="all muscles")
    ax.set_ylabel("mean activation", fontsize=7)
    ax.legend(fontsize=5, ncol=5, loc="upper left")
    ax = axs[-1]
    if "circuit" in f and len(f["circuit/time"]) > 0:
        ccols = columns(f["circuit"])
        v = f["circuit/data"][:][:, [i for i, c in enumerate(ccols) if c.endswith(".no_v")]]
        y = np.clip(0.25 * v + 0.34, 0, 1)
        tc = f["circuit/time"][:]
        ax.plot(tc, y.mean(axis=1), lw=0.8, label="mean")
        ax.fill_between(tc, y.min(axis=1), y.max(axis=1), alpha=0.3, label="range")
        ax.legend(fontsize=5, loc="upper left")
    ax.set_ylabel("oscillators' y_NO", fontsize=7)
    for ax in axs:
        ax.tick_params(labelsize=6)
    axs[-1].set_xlabel("time [s]", fontsize=7)
    axs[0].set_title(f"{name}: joints, muscles and oscillators", fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "movement.png"), dpi=110)
    plt.close(fig)


def write_windows_csv(f, out):
    if "contact_windows" not in f:
        return
    g = f["contact_windows"]
    with open(os.path.join(out, "contact_windows.csv"), "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["window_end_s"] + columns(g))
        for t, row in zip(g["time"][:], g["data"][:]):
            w.writerow([f"{t:.9g}"] + [f"{v:.9g}" for v in row])


def analyze_body(run_dir, times):
    out = os.path.join(run_dir, "analysis")
    os.makedirs(out, exist_ok=True)
    name = os.path.basename(os.path.normpath(run_dir))
    with h5py.File(os.path.join(run_dir, "results.h5"), "r") as f:
        body = Body(f)
        if len(body.t) == 0:
            raise SystemExit("analyze: the run stored no poses (output.poses.rate = 0)")
        posture(run_dir, f, body, times, out, name)
        contact_map(run_dir, f, body, out, name)
        tactile(f, out, name)
        movement(f, out, name)
        write_windows_csv(f, out)
    for p in sorted(os.listdir(out)):
        print("analysis:", os.path.join(out, p))
