#!/usr/bin/python3
"""Fetal muscle table from adult OpenSim models: writes models/fetus/muscles.toml (preset
mori2010) and models/fetus/muscles_gw20.toml (the gw20 preset's PCSA, by name), plus
docs/muscle_table/SCALING.md and docs/muscle_table/geometry_check.md.

Usage:  /usr/bin/python3 tools/opensim_muscles.py [--fetalsim build/fetalsim] [--no-check]
        (from the repository's root; writes models/fetus/muscles.toml, muscles_gw20.toml and
        docs/muscle_table/{SCALING.md, geometry_check.md})

Inputs (models/fetus/opensim/): bodies.csv, muscles.csv, path_points.csv, wraps.csv,
mapping.csv, body_segment_map.csv (tools/opensim_extract.py's output from the .osim files that
SOURCES.md names, and the muscle mapping), patella_in_tibia.csv; the fetal body
models/fetus/body.toml; the fetal segment masses from `fetalsim info` on two scenarios written
in a temporary folder (model.file = tpd.toml for mori2010, gw20.toml for gw20).
Python 3.11 + numpy.

RULES (also in docs/muscle_table/SCALING.md, with the numbers)
--------------------------------------------------------------
Frames. Ours (body.toml): x = the body's right, y = forward, z = up; every segment frame is
parallel to the stomach's in the zero posture (checked with `fetalsim info --straight
--points`), its origin at the segment's proximal joint (the stomach's at its centre, between
the hip joint at z = -0.0175 and the chest joint at z = +0.0175). OpenSim (all models but DAS3):
x anterior, y up, z right; a right-side point maps by the proper rotation p_ours = (z, x, y).
DAS3's humerus/ulna/radius frames have the thorax's axes x right, y up, z posterior
(p_ours = (x, -z, y)); its hand bodies are turned -90 deg about y and are first carried into
the radius frame by R_in_parent (= the relative R_in_ground).

1. Grouping. Every OpenSim body belongs to one of our segments (body_segment_map.csv). A point
   is carried to the group's reference body by the model's tree at its default pose
   (origin_in_parent / R_in_parent of bodies.csv, i.e. the default-pose R_in_ground of the two
   bodies): talus/calcn/toes -> talus, lumbar1-5 + Abdomen -> lumbar5, thoracic1-12 + ribs +
   sternum -> thoracic12, cerv1-7 -> cerv7, skull + jaw -> skull, clavicle + scapula ->
   clavicle, ulna + radius -> ulna, hand bodies -> the forearm's reference (ulna), patella ->
   tibia (at knee angle 0), pelvis + sacrum -> pelvis. NeckShoulder's (Seth 2019) scapula and
   clavicle frames are the MoBL ones of the Cyclist model (same gleno-humeral centre, shared
   attachments within 1 cm): their points go through the Cyclist's girdle.
2. Origin and axes. The point is taken relative to the group's proximal joint centre c
   (stomach: L5/S1; chest: T12/L1; neck: C7/T1; head: C1/skull; shoulder: sterno-clavicular;
   upper arm: gleno-humeral; forearm: elbow; hand: wrist; thigh: hip; shank: knee; foot:
   ankle), turned by the alignment rotation A (the smallest rotation that takes the adult
   joint-to-joint line onto the segment's nominal axis: +y for trunk and neck, -y for the
   limbs, +z = lateral for the shoulder girdle), mapped to our axes (M above) and placed at our
   proximal joint: p = o + S * (M A (p_ref - c)).
   Head: no alignment (the skull frame). Hand and foot: the forearm's / shank's alignment
   (they continue the parent's line in the zero posture). Models without the proximal joint
   are anchored at the joint they have: the Mortensen and NeckShoulder thorax at C7/T1 (our
   neck joint, (0, 0, 0.036) in the chest frame; their thorax frame taken as upright, as the
   Cyclist's aligned chest), the Wrist model's humerus (its ground) at the elbow (our
   (0, 0, -0.034)); their long-axis scale is borrowed (Cyclist chest, Arm26 humerus).
   Two joints of ours are not where a scaled adult has them, and there a point is placed
   relative to the joint its muscle crosses:
   - hip: the adult lumbar joint lies 3-6 cm behind the hip centres, ours directly above the
     thigh joints. The pelvis is not rotated (its frame is upright); points of muscles that
     cross the hip joint are placed relative to the hip centre (= our thigh joint), points of
     trunk muscles relative to the lumbar joint (= our stomach-hip joint).
   - shoulder: the aligned girdle frame (clavicle line lateral) is yawed about 23 deg against
     the humerus (the clavicle runs back); shoulder points of muscles that cross the
     gleno-humeral joint are placed relative to the GH centre in the humerus's orientation at
     the default pose (arm hanging), the other shoulder points relative to the SC joint.
3. Scale S (diagonal, in our axes). Along the long axis: our joint-to-joint length / the
   model's (per model; hip: the vertical lumbar-to-hip distance). Across: our skin semi-axis or
   radius / the adult's skin half-width or circumference radius (adult male means of the 1988
   US Army anthropometric survey, ANSUR, Gordon et al. 1989, values quoted from memory, about
   +-5 %; table in SCALING.md), with two exceptions: the hip's lateral scale is our
   thigh-joint half spacing / the model's hip-centre half spacing (0.013 / 0.0773 = 0.168; the
   skin ratio 0.131 would put the adult hip centres 2.9 mm medial of ours), and the shoulder
   girdle, which has no adult counterpart of our 5 mm capsule, takes the chest's front-back
   and vertical scales (the scapula and clavicle keep their place on the thorax). Head, hand and
   foot (no distal joint of ours) are scaled by skin dimensions on all three axes.
4. Skin. Each point must lie inside or on its segment's skin (capsule, ellipsoid or Barr
   superellipsoid of body.toml). A point outside is moved to the nearest skin point and 0.5 mm
   inward along the skin normal; its distance outside is reported per muscle. A right muscle's
   point on a midline segment (stomach, chest, hip, neck, head) gets x >= 0 (clamped).
5. Path. The source line's points in path order (reversed where the file lists the insertion
   first, so that `origin` is the anatomical origin); ConditionalPathPoints inactive at the
   model's default pose are dropped, active ones kept (one exception, DROP_POINTS: the
   brachialis's humeral conditional point, active only below 47 deg of elbow flexion, while our
   elbow starts at 110 deg); MovingPathPoints at their default value (path_points.csv). A via
   point on a segment off the chain between the origin's and the insertion's segment is
   dropped (none is, with the lines used). Wrap objects are not modelled (SCALING.md lists the
   lines that use them; rule 8 is a study of the knee's), except that pronator teres and
   quadratus get one via point in front of the forearm axis (FRONT_VIA): our forearm pronates
   about its own axis, and without it their straight lines pass behind that axis and supinate.
6. Lines other than mapping.csv's (GEOMETRY; Fmax and masses stay mapping.csv's): the wrist
   muscles from the Wrist model (Gonzalez 1997), pronator teres and quadratus from DAS3's Delft
   lines (the Holzbaur-named DAS3 lines have their radius points turned about 90 deg about the
   forearm axis against the model's own radius and hand), trapezius superior and levator
   scapulae from NeckShoulder (Seth girdle frames), the psoas origin from the Cyclist's lumbar
   fascicle. Muscles whose two ends fall on one of our segments (MOVE, GEOMETRY): obliquus
   capitis inferior's C1 end goes to the head; pronator quadratus's and the supinator's ulnar
   ends are replaced by the medial / lateral end of the elbow's flexion axis on the upper arm.
   The external oblique's lower end (linea alba, below L5/S1) goes to the hip. The six muscles
   of MODEL.md that no model has are placed by hand (HAND, "anatomical description, no model").
7. PCSA. Adult PCSA = adult Fmax (sum over the muscle's bundles, mapping.csv) / (9.8 * 6.3)
   cm^2 (MODEL.md 4.2; for the six hand-placed muscles a published or estimated adult PCSA);
   fetal PCSA = adult PCSA * (m_fetal / m_adult)^(2/3), m = the mass of the muscle's
   (anatomical) insertion segment: for the adult the sum of the OpenSim bodies our segment
   merges, in the model the Fmax comes from (Mortensen's chest, a 62.6 kg rigid torso that
   carries the whole body, is replaced by the Cyclist thorax, 15.26 kg); for the fetus the
   segment mass `fetalsim info` prints (mori2010: tpd.toml; gw20: gw20.toml).
8. Knee wraps, a study option (--knee-wraps; off for the table in the repository, see
   docs/muscle_table/README.md "Range ends"): Rajagopal's condyle cylinders over which the
   quadriceps, the hamstrings and gracilis run (KnExt_at_fem on the femur; ST_, SM_ and
   GR_at_condyles on the tibia; all unconstrained, quadrant "all", as ours are, taken the
   shortest way round; not BF_at_gastroc, constrained to one side, nor Gastroc_at_condyles, see
   KNEE_WRAPS) become `[[wrap]]` cylinders on the thigh and shank, mirrored to the left, and
   each muscle whose source line uses one lists it in `wrap`. The centre maps as a point
   (rules 1-3, without the skin check); the axis is the adult axis carried by the same linear
   map L = S M A, normalised; the radius is the adult radius times sqrt(s1 s2), s1 and s2 the
   singular values of L on the plane normal to the adult axis (the circle maps to an ellipse of
   semi-axes r s1 and r s2: the cylinder of the same cross-section area).
   --patella-on-thigh, also a study option: the patella's points (rule 1: in the tibia at our
   initial knee angle) carried into the thigh frame at that angle, so that the patella moves
   with the femur instead of the tibia.
"""
import argparse
import csv
import math
import os
import re
import subprocess
import sys
import tomllib

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HERE = os.path.join(ROOT, 'models', 'fetus', 'opensim')   # the reference data
MODEL_DIR = os.path.join(ROOT, 'models', 'fetus')
BODY_TOML = os.path.join(MODEL_DIR, 'body.toml')
DOC_DIR = os.path.join(ROOT, 'docs', 'muscle_table')
RIGHT = '_right'
MIDLINE = ('stomach', 'chest', 'hip', 'neck', 'head')
PCSA_PER_N = 1.0 / (9.8 * 6.3)       # cm^2 per N (MODEL.md 4.2: Fmax = 9.8 * 6.3 * PCSA)
PULL_IN = 0.0005                     # m: pulled points end this far inside the skin


# ----------------------------------------------------------------------------- CSV data

def read_csv(name):
    with open(os.path.join(HERE, name), newline='') as f:
        return list(csv.DictReader(f))


BODIES = {(r['model'], r['body']): r for r in read_csv('bodies.csv')}
MUSCLES = {(r['model'], r['muscle']): r for r in read_csv('muscles.csv')}
PATHS = {}
for r in read_csv('path_points.csv'):
    PATHS.setdefault((r['model'], r['muscle']), []).append(r)
for v in PATHS.values():
    v.sort(key=lambda r: int(r['index']))
MAPPING = read_csv('mapping.csv')
BODY_SEGMENT = {(r['model'], r['opensim_body']): r['segment'] for r in read_csv('body_segment_map.csv')}
BODY_SEGMENT[('Wrist', 'ground')] = 'upper_arm_right'   # the Wrist model's ground is its humerus
for (_m, _b) in list(BODIES):                            # the Wrist model's carpal/metacarpal bodies: hand
    if _m == 'Wrist' and _b not in ('ulna', 'radius', 'rotaxis'):
        BODY_SEGMENT[(_m, _b)] = 'hand_right'
WRAPS = read_csv('wraps.csv')
# Two of the knee's cylinders are left out, both because our cylinders are taken the shortest
# way round (no one-sided wrap in the format):
# - BF_at_gastroc_r: its quadrant is "y" (one side only); taken the shortest way round it turns
#   the short biceps femoris into an extensor in the initial posture (-2.69 mm -> +0.72 mm);
# - Gastroc_at_condyles_r: the gastrocnemii's straight lines pass within 1 mm of its axis in the
#   adult's straight knee (0.3 mm in ours), so the shorter way round is a matter of tenths of a
#   millimetre; in the fetus it is the front, and the medial head extends the straight knee.
KNEE_WRAPS = ('KnExt_at_fem_r', 'ST_at_condyles_r', 'SM_at_condyles_r', 'GR_at_condyles_r')
# The table's options (main(): --knee-wraps, --patella-on-thigh); both off for the table in the
# repository: docs/muscle_table/README.md ("Range ends") gives what each does to the knee.
OPTIONS = {'knee_wraps': False, 'patella_on_thigh': False}


def modelled_wraps():
    return KNEE_WRAPS if OPTIONS['knee_wraps'] else ()


def f3(row, key, sfx=('_x', '_y', '_z')):
    return np.array([float(row[key + s]) for s in sfx])


# ----------------------------------------------------------------------------- rigid transforms

def rot_axis(axis, ang):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    x, y, z = axis
    c, s, C = math.cos(ang), math.sin(ang), 1 - math.cos(ang)
    return np.array([[c + x * x * C, x * y * C - z * s, x * z * C + y * s],
                     [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
                     [z * x * C - y * s, z * y * C + x * s, c + z * z * C]])


def rot_xyz(e):
    """Body-fixed X-Y-Z angles (rad) -> rotation (frame in parent), as extract_osim.py."""
    return rot_axis((1, 0, 0), e[0]) @ rot_axis((0, 1, 0), e[1]) @ rot_axis((0, 0, 1), e[2])


def rot_between(a, b):
    """The smallest rotation taking direction a onto direction b."""
    a = a / np.linalg.norm(a)
    b = b / np.linalg.norm(b)
    v = np.cross(a, b)
    s, c = np.linalg.norm(v), float(a @ b)
    if s < 1e-12:
        return np.eye(3)
    return rot_axis(v, math.atan2(s, c))


class X:
    """Pose of frame F in frame B: p_B = R p_F + t."""

    def __init__(self, R=None, t=None):
        self.R = np.eye(3) if R is None else np.asarray(R, float)
        self.t = np.zeros(3) if t is None else np.asarray(t, float)

    def __mul__(self, o):
        return X(self.R @ o.R, self.R @ o.t + self.t)

    def inv(self):
        return X(self.R.T, -self.R.T @ self.t)

    def __call__(self, p):
        return self.R @ np.asarray(p, float) + self.t


def parent_of(model, body):
    if body == 'ground':
        return None
    return BODIES[(model, body)]['parent_body']


def pose_in_parent(model, body):
    r = BODIES[(model, body)]
    try:
        t = f3(r, 'origin_in_parent')
        e = f3(r, 'R_in_parent', ('_rx', '_ry', '_rz'))
    except ValueError:
        raise ValueError('%s: the pose of %s in %s is not known (%s)' % (model, body, r['parent_body'], r['note']))
    return X(rot_xyz(e), t)


def chain_up(model, body):
    out = [body]
    while out[-1] != 'ground':
        out.append(parent_of(model, out[-1]))
    return out


def pose_in(model, body, ref):
    """Pose of `body` in `ref` at the model's default pose, through their common ancestor."""
    if body == ref:
        return X()
    up_b, up_r = chain_up(model, body), chain_up(model, ref)
    lca = next(b for b in up_b if b in up_r)

    def from_lca(b):
        Xf = X()
        path = []
        while b != lca:
            path.append(b)
            b = parent_of(model, b)
        for bb in reversed(path):
            Xf = Xf * pose_in_parent(model, bb)
        return Xf

    return from_lca(ref).inv() * from_lca(body)


def joint_centre(model, joint, ref):
    """A joint's centre (its child frame's origin) in `ref`, default pose."""
    rows = [r for (m, b), r in BODIES.items() if m == model and r['joint'] == joint]
    if len(rows) != 1:
        raise KeyError('%s: joint %s' % (model, joint))
    r = rows[0]
    return pose_in(model, r['body'], ref)(f3(r, 'in_child'))


# ----------------------------------------------------------------------------- our body

with open(BODY_TOML, 'rb') as f:
    OURS = tomllib.load(f)
SEGS = {s['name']: s for s in OURS['segment']}
SKINS = {s['segment']: s for s in OURS['skin']}


def our_parent(seg):
    p = SEGS[seg]['parent']
    return None if p == 'ground' else p


def our_joint_pos(seg):
    """Position of seg's proximal joint in its parent's frame."""
    return np.array(SEGS[seg]['joint_frame']['position'], float)


def our_origin_zero(seg):
    """Segment origin in ground in the zero posture (all frames parallel there)."""
    s = SEGS[seg]
    if our_parent(seg) is None:
        return np.array(s['joint_frame']['position'], float) - np.array(s.get('segment_frame', {}).get('position', [0, 0, 0]), float)
    return our_origin_zero(our_parent(seg)) + our_joint_pos(seg)


def our_ancestry(seg):
    out = [seg]
    while our_parent(out[-1]) is not None:
        out.append(our_parent(out[-1]))
    return out


def our_chain(a, b):
    """Segments on the tree path from a to b, in order."""
    ua, ub = our_ancestry(a), our_ancestry(b)
    lca = next(s for s in ua if s in ub)
    return ua[:ua.index(lca) + 1] + list(reversed(ub[:ub.index(lca)]))


def subtree_has(root, seg):
    return root in our_ancestry(seg)


# ---- skin shapes: signed distance, nearest skin point and normal, in the segment frame

class Skin:
    def __init__(self, seg):
        k = SKINS[seg]
        self.seg = seg
        self.shape = k['shape']
        self.pos = np.array(k.get('position', [0, 0, 0]), float)
        self.R = rot_xyz(np.radians(k.get('euler_xyz_deg', [0, 0, 0])))
        if self.shape == 'capsule':
            self.r, self.h = k['radius'], 0.5 * k['length']
        else:
            self.a = np.array(k['semi_axes'], float)
            self.e1 = k.get('e1', 1.0)
            self.e2 = k.get('e2', 1.0)

    def to_local(self, p):
        return self.R.T @ (np.asarray(p, float) - self.pos)

    def to_seg(self, q):
        return self.R @ q + self.pos

    def F(self, q):
        a, e1, e2 = self.a, self.e1, self.e2
        xy = abs(q[0] / a[0]) ** (2 / e2) + abs(q[1] / a[1]) ** (2 / e2)
        return xy ** (e2 / e1) + abs(q[2] / a[2]) ** (2 / e1)

    def surf(self, beta, w):
        def sp(t, e):
            return np.sign(t) * np.abs(t) ** e
        cb = sp(np.cos(beta), self.e1)
        return np.stack([self.a[0] * cb * sp(np.cos(w), self.e2), self.a[1] * cb * sp(np.sin(w), self.e2),
                         self.a[2] * sp(np.sin(beta), self.e1)], axis=-1)

    def nearest(self, p):
        """(signed distance, nearest skin point, outward normal), all in the segment frame."""
        q = self.to_local(p)
        if self.shape == 'capsule':
            zc = min(max(q[2], -self.h), self.h)
            axis = np.array([0, 0, zc])
            d = q - axis
            n = np.linalg.norm(d)
            u = d / n if n > 1e-12 else np.array([1.0, 0, 0])
            s = axis + self.r * u
            return n - self.r, self.to_seg(s), self.R @ u
        # (super)ellipsoid: grid search over Barr's parameters, then refine
        B, W = np.meshgrid(np.linspace(-math.pi / 2, math.pi / 2, 91), np.linspace(-math.pi, math.pi, 181), indexing='ij')
        pts = self.surf(B, W)
        d2 = ((pts - q) ** 2).sum(-1)
        i, j = np.unravel_index(np.argmin(d2), d2.shape)
        b, w = B[i, j], W[i, j]
        step = math.pi / 90
        best = d2[i, j]
        for _ in range(60):
            bb = np.clip(b + step * np.array([-1, 0, 1]), -math.pi / 2, math.pi / 2)
            ww = w + step * np.array([-1, 0, 1])
            BB, WW = np.meshgrid(bb, ww, indexing='ij')
            pp = self.surf(BB, WW)
            dd = ((pp - q) ** 2).sum(-1)
            k = np.unravel_index(np.argmin(dd), dd.shape)
            if dd[k] < best - 1e-18:
                best, b, w = dd[k], BB[k], WW[k]
            else:
                step *= 0.5
        s = self.surf(np.array(b), np.array(w))
        # outward normal from the gradient of the inside-outside function
        g = np.zeros(3)
        hstep = 1e-7
        for c in range(3):
            dq = np.zeros(3)
            dq[c] = hstep
            g[c] = (self.F(s + dq) - self.F(s - dq)) / (2 * hstep)
        n = g / np.linalg.norm(g)
        dist = math.sqrt(best)
        inside = self.F(q) <= 1.0
        return (-dist if inside else dist), self.to_seg(s), self.R @ n


SKIN = {s: Skin(s) for s in SKINS}


def our_length(seg):
    """Our joint-to-joint length (the distal joint's distance from the proximal one)."""
    dist = {'stomach': 0.035, 'chest': float(our_joint_pos('neck')[2]), 'hip': -float(our_joint_pos('thigh_right')[2]),
            'neck': float(our_joint_pos('head')[2]), 'shoulder_right': float(our_joint_pos('upper_arm_right')[0]),
            'upper_arm_right': -float(our_joint_pos('forearm_right')[2]), 'forearm_right': -float(our_joint_pos('hand_right')[2]),
            'thigh_right': -float(our_joint_pos('shank_right')[2]), 'shank_right': -float(our_joint_pos('foot_right')[2])}
    if seg == 'stomach':
        return float(our_joint_pos('chest')[2] - our_joint_pos('hip')[2])
    return dist[seg]


# ----------------------------------------------------------------------------- adult widths

# Adult male means, US Army anthropometric survey 1988 (ANSUR; C. C. Gordon et al., 1989,
# "1988 Anthropometric Survey of U.S. Army Personnel: Methods and Summary Statistics", Natick
# TR-89/044), quoted from memory (about +-5 %), mm. Limb radii = circumference / 2 pi, the mean
# of the segment's proximal and distal circumferences (our limbs are constant-radius capsules).
ANSUR = {
    'neck circumference': 379,
    'chest breadth': 332, 'chest depth': 245,
    'waist breadth': 317, 'waist depth': 229,
    'hip breadth': 348, 'buttock depth': 240,
    'axillary arm circumference': 330, 'elbow circumference': 270,
    'forearm circumference': 280, 'wrist circumference': 175,
    'thigh circumference': 596, 'lower thigh circumference': 405,
    'calf circumference': 379, 'ankle circumference': 227,
    'head breadth': 155, 'head length': 197, 'head height (vertex-menton)': 232,
    'hand breadth (metacarpal)': 89, 'hand length': 194, 'hand thickness (metacarpal)': 30,
    'foot length': 270, 'foot breadth': 101, 'ankle joint height above the sole': 75,
}


def _r(*circ):
    return sum(ANSUR[c] for c in circ) / len(circ) / (2 * math.pi) * 1e-3


def _half(k):
    return 0.5e-3 * ANSUR[k]


def transverse_scales():
    """Our skin half-width / the adult's, per segment, in our axes (x, y) or (x, y, z)."""
    sk = SKINS
    T = {
        'stomach': (sk['stomach']['semi_axes'][0] / _half('waist breadth'), sk['stomach']['semi_axes'][1] / _half('waist depth')),
        'chest': (sk['chest']['semi_axes'][0] / _half('chest breadth'), sk['chest']['semi_axes'][1] / _half('chest depth')),
        'hip': (None, sk['hip']['semi_axes'][1] / _half('buttock depth')),   # x from the hip centres
        'neck': (sk['neck']['radius'] / _r('neck circumference'),) * 2,
        'upper_arm_right': (sk['upper_arm_right']['radius'] / _r('axillary arm circumference', 'elbow circumference'),) * 2,
        'forearm_right': (sk['forearm_right']['radius'] / _r('forearm circumference', 'wrist circumference'),) * 2,
        'thigh_right': (sk['thigh_right']['radius'] / _r('thigh circumference', 'lower thigh circumference'),) * 2,
        'shank_right': (sk['shank_right']['radius'] / _r('calf circumference', 'ankle circumference'),) * 2,
    }
    h = sk['head']['semi_axes']
    T['head'] = (h[0] / _half('head breadth'), h[1] / _half('head length'), h[2] / _half('head height (vertex-menton)'))
    a = sk['hand_right']['semi_axes']
    T['hand_right'] = (a[0] / _half('hand breadth (metacarpal)'), a[1] / _half('hand thickness (metacarpal)'),
                       2 * a[2] / (1e-3 * ANSUR['hand length']))
    f, fp = sk['foot_right']['semi_axes'], sk['foot_right']['position']
    T['foot_right'] = (f[0] / _half('foot breadth'), 2 * f[1] / (1e-3 * ANSUR['foot length']),
                       (f[2] - fp[2]) / (1e-3 * ANSUR['ankle joint height above the sole']))
    return T


TRANS = transverse_scales()

# ----------------------------------------------------------------------------- adult groups

M_STD = np.array([[0, 0, 1], [1, 0, 0], [0, 1, 0]], float)   # OpenSim (x ant, y up, z right) -> ours
M_DAS = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], float)  # DAS3 (x right, y up, z post) -> ours
UP, DOWN, LAT = np.array([0, 1.0, 0]), np.array([0, -1.0, 0]), np.array([0, 0, 1.0])

# (model, segment): ref body, proximal joint, distal joints, nominal long axis, axes
GROUP_DEFS = {
    ('Rajagopal2016', 'hip'): ('pelvis', 'back', ['hip_r', 'hip_l'], DOWN),
    ('Rajagopal2016', 'thigh_right'): ('femur_r', 'hip_r', ['walker_knee_r'], DOWN),
    ('Rajagopal2016', 'shank_right'): ('tibia_r', 'walker_knee_r', ['ankle_r'], DOWN),
    ('Rajagopal2016', 'foot_right'): ('talus_r', 'ankle_r', None, None),
    ('Hamner2010', 'hip'): ('pelvis', 'back', ['hip_r', 'hip_l'], DOWN),
    ('Hamner2010', 'thigh_right'): ('femur_r', 'hip_r', ['knee_r'], DOWN),
    ('Cyclist', 'hip'): ('pelvis', 'L5_S1_IVDjnt', ['hip_r', 'hip_l'], DOWN),
    ('Cyclist', 'thigh_right'): ('femur_r', 'hip_r', ['walker_knee_r'], DOWN),
    ('Cyclist', 'stomach'): ('lumbar5', 'L5_S1_IVDjnt', ['T12_L1_IVDjnt'], UP),
    ('Cyclist', 'chest'): ('thoracic12', 'T12_L1_IVDjnt', ['T1_head_neck'], UP),
    ('Cyclist', 'shoulder_right'): ('clavicle_R', 'sterR_clavR_jnt', ['shoulder_R'], LAT),
    ('Cyclist', 'upper_arm_right'): ('humerus_r', 'shoulder_R', ['elbow_r'], DOWN),
    ('Cyclist', 'forearm_right'): ('ulna_r', 'elbow_r', ['radius_hand_r'], DOWN),
    ('Cyclist', 'hand_right'): ('hand_r', 'radius_hand_r', None, None),
    ('Mortensen', 'neck'): ('cerv7', 'auxt1jnt', ['aux1jnt'], UP),
    ('Mortensen', 'head'): ('skull', 'aux1jnt', None, None),
    ('Mortensen', 'chest'): ('spine', 'auxt1jnt', 'anchor', None),
    ('NeckShoulder', 'neck'): ('cerv7', 'auxt1jnt', ['aux1jnt'], UP),
    ('NeckShoulder', 'head'): ('skull', 'aux1jnt', None, None),
    ('NeckShoulder', 'chest'): ('thorax', 'auxt1jnt', 'anchor', None),
    ('NeckShoulder', 'upper_arm_right'): ('humerus', 'GlenoHumeral', ['elbow'], DOWN),
    ('DAS3', 'upper_arm_right'): ('humerus_r', 'gh3', ['hu'], DOWN),
    ('DAS3', 'forearm_right'): ('ulna_r', 'hu', ['radiocarpal'], DOWN),
    ('Wrist', 'upper_arm_right'): ('ground', 'elbow', 'anchor', None),
    ('Wrist', 'forearm_right'): ('ulna', 'elbow', ['rotaxis-auxprfem'], DOWN),
    ('Wrist', 'hand_right'): ('ulna', 'rotaxis-auxprfem', None, None),
}
END_PARENT = {'hand_right': 'forearm_right', 'foot_right': 'shank_right'}
# Bodies of a model mapped through another model's identical bone frames (checked on shared
# muscles: NeckShoulder's (Seth 2019) scapula and clavicle frames are the MoBL ones of the
# Cyclist model; the gleno-humeral centre is the same point, -0.0096, -0.034, 0.009, and four
# shared attachments agree within 1 cm).
SUBST = {('NeckShoulder', 'scapula'): ('Cyclist', 'scapula_R'), ('NeckShoulder', 'clavicle'): ('Cyclist', 'clavicle_R')}


class Group:
    pass


def frames_of(model):
    return M_DAS if model == 'DAS3' else M_STD


def build_group(model, seg):
    ref, prox, dist, nominal = GROUP_DEFS[(model, seg)]
    g = Group()
    g.model, g.seg, g.M = model, seg, frames_of(model)
    g.o = np.zeros(3)
    g.notes = []
    if seg == 'stomach':
        g.o = our_joint_pos('hip')                  # L5/S1 = our stomach-hip joint
    if seg in END_PARENT:                          # hand, foot: the parent's reference and alignment
        pg = group(model, END_PARENT[seg])
        g.ref, g.A = pg.ref, pg.A
        g.c = joint_centre(model, prox, g.ref)
        g.S = np.array(TRANS[seg])
        g.L_adult = None
        return g
    g.ref = ref
    g.c = joint_centre(model, prox, ref)
    if dist is None:                               # head: skull frame, skin scales
        g.A = np.eye(3)
        g.S = np.array(TRANS[seg])
        g.L_adult = None
        return g
    if dist == 'anchor':                           # anchored at the only joint the model has
        g.A = np.eye(3)
        if seg == 'chest':
            g.o = our_joint_pos('neck')
            cy = group('Cyclist', 'chest')
            g.S = np.array([TRANS['chest'][0], TRANS['chest'][1], cy.S[2]])
            g.notes.append('anchored at C7/T1 = our neck joint; long scale of the Cyclist chest')
        elif seg == 'upper_arm_right':
            g.o = our_joint_pos('forearm_right')
            L = np.linalg.norm(joint_centre('Arm26', 'r_elbow', 'r_humerus'))
            g.S = np.array([TRANS[seg][0], TRANS[seg][1], our_length(seg) / L])
            g.notes.append('anchored at the elbow; long scale of the Arm26 humerus (%.4f m)' % L)
        g.L_adult = None
        return g
    cs = [joint_centre(model, j, ref) for j in dist]
    d = np.mean(cs, axis=0) - g.c
    g.A = rot_between(d, nominal)
    g.L_adult = float(np.linalg.norm(d))
    g.distal = dict(zip(dist, cs))
    s_long = our_length(seg) / g.L_adult
    if seg == 'hip':
        # The pelvis stays upright (its frame is anatomical; lining the lumbar joint up over the
        # hip centres would tilt it back 11-22 deg). Long scale: the vertical lumbar-to-hip
        # distance; lateral: the hip centres' half spacing. Points of muscles that cross the hip
        # joint are placed relative to the hip centre (our thigh joint), the others relative to
        # the lumbar joint (to_ours_point).
        g.A = np.eye(3)
        g.L_adult = float(-d[1])
        s_long = our_length(seg) / g.L_adult
        half = abs(cs[0][2] - np.mean(cs, axis=0)[2])
        g.S = np.array([our_joint_pos('thigh_right')[0] / half, TRANS['hip'][1], s_long])
        g.hip_half = half
        g.c_hip, g.o_hip = cs[0], our_joint_pos('thigh_right')
        g.ap_offset = float(d[0])
    elif seg == 'shoulder_right':
        cy = group('Cyclist', 'chest')
        g.S = np.array([s_long, cy.S[1], cy.S[2]])
    else:
        g.S = np.array([TRANS[seg][0], TRANS[seg][1], s_long])
    return g


_GROUPS = {}


def group(model, seg):
    if (model, seg) not in _GROUPS:
        _GROUPS[(model, seg)] = build_group(model, seg)
    return _GROUPS[(model, seg)]


def to_ours(g, p_ref, about_hip=False):
    if about_hip:
        return g.o_hip + g.S * (g.M @ g.A @ (np.asarray(p_ref, float) - g.c_hip))
    return g.o + g.S * (g.M @ g.A @ (np.asarray(p_ref, float) - g.c))


def adult_to_axes(g, p_ref):
    """Unscaled: the adult point relative to the group's proximal centre, in our axes."""
    return g.M @ g.A @ (np.asarray(p_ref, float) - g.c)


def wrap_name(obj):
    """Our name of a right-side source wrap object: KnExt_at_fem_r -> KnExt_at_fem_right."""
    return obj[:-2] + RIGHT


def map_wrap(obj):
    """Rule 8: a Rajagopal wrap cylinder as ours (segment, centre, axis, radius)."""
    w = [r for r in WRAPS if r['model'] == 'Rajagopal2016' and r['wrap_object'] == obj]
    if len(w) != 1 or w[0]['type'] != 'WrapCylinder':
        raise ValueError('%s: not one WrapCylinder of Rajagopal2016 in wraps.csv' % obj)
    w = w[0]
    seg = BODY_SEGMENT[(w['model'], w['body'])]
    g = group(w['model'], seg)
    T = pose_in(w['model'], w['body'], g.ref)
    c = T(np.array([float(w['translation_%s' % k]) for k in 'xyz']))
    axis = T.R @ rot_xyz([float(w['rot_%s' % k]) for k in 'xyz']) @ np.array([0.0, 0.0, 1.0])
    L = np.diag(g.S) @ g.M @ g.A
    d = L @ axis
    d /= np.linalg.norm(d)
    # an orthonormal basis of the plane normal to the adult axis: the null space of axis^T
    plane = np.linalg.svd(axis.reshape(1, 3))[2][1:].T
    s1, s2 = np.linalg.svd(L @ plane, compute_uv=False)
    r_adult = float(w['radius'])
    return dict(obj=obj, name=wrap_name(obj), seg=seg, centre=to_ours(g, c), axis=d, radius=r_adult * math.sqrt(s1 * s2),
                r_adult=r_adult, s=(s1, s2), quadrant=w['quadrant'])


# ----------------------------------------------------------------------------- muscle specs

# Anatomical insertion segment of every muscle (the path is reversed where the source lists it
# first; the PCSA scaling uses its mass).
INSERTION = {
    'sternocleidomastoid': 'head', 'splenius_capitis': 'head', 'splenius_cervicis': 'neck',
    'semispinalis_capitis': 'head', 'longus_colli': 'neck', 'longus_capitis': 'head',
    'scalenus_anterior': 'chest', 'scalenus_medius': 'chest', 'scalenus_posterior': 'chest',
    'rectus_capitis_posterior_major': 'head', 'obliquus_capitis_inferior': 'head',
    'rectus_abdominis': 'chest', 'external_oblique': 'hip', 'internal_oblique': 'stomach',
    'iliocostalis_lumborum': 'chest', 'iliocostalis_thoracis': 'neck', 'longissimus': 'chest',
    'spinalis': 'chest', 'multifidus': 'stomach', 'quadratus_lumborum': 'chest',
}
for _r in MAPPING:
    INSERTION.setdefault(_r['muscle'], {
        'shoulder_girdle': 'shoulder_right', 'glenohumeral': 'upper_arm_right', 'elbow_forearm': 'forearm_right',
        'wrist': 'hand_right', 'hip': 'thigh_right', 'knee': 'shank_right', 'ankle': 'foot_right'}.get(_r['group']))
for _m in ('tensor_fasciae_latae', 'gracilis', 'sartorius'):
    INSERTION[_m] = 'shank_right'


def path_of(model, muscle, keep=None):
    """The line's points [(model, body, xyz, label)], conditional points inactive at the
    default pose dropped (returned separately)."""
    pts, dropped = [], []
    for r in PATHS[(model, muscle)]:
        if keep is not None and int(r['index']) not in keep:
            continue
        lab = '%s %s[%s] %s' % (model, muscle, r['index'], r['type'])
        if r['type'] == 'MovingPathPoint':
            lab += ' (at its default)'
        if 'INACTIVE' in r['note']:
            dropped.append(lab + ' inactive at the default pose')
            continue
        pts.append(dict(model=model, body=r['body'], xyz=np.array([float(r['x']), float(r['y']), float(r['z'])]), label=lab))
    return pts, dropped


# Lines other than mapping.csv's `line_muscle` (geometry only; Fmax and mass stay mapping.csv's
# unless said): name -> (list of (model, muscle, indices or None), note)
GEOMETRY = {
    'psoas': ([('Cyclist', 'Ps_L2_L3_IVD_r', [0]), ('Cyclist', 'psoas_r', [1, 2, 3])],
              'origin moved from the pelvis (Rajagopal puts it there, the model has no lumbar spine) to the '
              'L2/L3 disc, the middle of the T12-L4 origin (Cyclist Christophy fascicle Ps_L2_L3_IVD_r, point 0); the '
              'pelvic brim and femur points are the Cyclist psoas_r, identical to Rajagopal2016 psoas_r'),
    'pronator_teres': ([('DAS3', 'pron_teres_1', None)],
                       'geometry: the DAS3 Delft line pron_teres_1 (humeral head), not DAS3 "PT": the Holzbaur-named '
                       'lines in das4_v4.osim (PT, PQ, FCR ... ECU) have their radius points turned about 90 deg about '
                       'the forearm axis relative to the model\'s own radius and hand (FCR passes from the ulnar side of '
                       'the distal radius to a radial insertion, ECRL/ECRB lie in front of the wrist); Fmax that of PT'),
    'pronator_quadratus': ([('fetal', 'upper_arm_right', (-0.005, 0.0, -0.034),
                             'by hand: medial end of the elbow flexion axis, 1 mm under the skin (stands for the ulna)'),
                            ('DAS3', 'pron_quad_2', [0])],
                           'the ulnar end moved to the upper arm: our forearm pronates as one body about the elbow, so a '
                           'radius-ulna line has no moment, and the ulna does not pronate (it only flexes with the '
                           'forearm); the origin is placed on the medial end of the elbow\'s flexion axis (so the line '
                           'has no flexion moment, as PQ has none, in any elbow angle), the insertion is the distal '
                           'anterior radius (DAS3 Delft line pron_quad_2, point 0); Fmax that of DAS3 PQ'),
    'supinator': ([('fetal', 'upper_arm_right', (0.005, 0.0, -0.034),
                    'by hand: lateral epicondyle / radial collateral ligament at the lateral end of the elbow flexion axis, 1 mm under the skin'),
                   ('Cyclist', 'SUP_r', [1, 0])],
                  'the ulnar end (supinator crest, SUP_r point 2) replaced by the humeral origin (lateral epicondyle '
                  'and radial collateral ligament), placed on the lateral end of the elbow\'s flexion axis so that the '
                  'line crosses the elbow (whose second axis is our pronation) and supinates in every elbow angle (from '
                  'the posterior epicondyle point ANC_r[0] it supinated at 0 deg but pronated at the initial 110 deg); '
                  'insertion points SUP_r 1 and 0 on the anterior proximal radius'),
    'flexor_carpi_radialis': ([('Wrist', 'FCR', None)], None),
    'flexor_carpi_ulnaris': ([('Wrist', 'FCU', None)], None),
    'palmaris_longus': ([('Wrist', 'PL', None)], None),
    'extensor_carpi_radialis_longus': ([('Wrist', 'ECRL', None)], None),
    'extensor_carpi_radialis_brevis': ([('Wrist', 'ECRB', None)], None),
    'extensor_carpi_ulnaris': ([('Wrist', 'ECU_pre-surgery', None)], None),
    'trapezius_superior': ([('NeckShoulder', 'trap_cl', None)],
                           'geometry: NeckShoulder trap_cl (Mortensen\'s line on the Seth clavicle, whose frame is the '
                           'Cyclist/MoBL one); Mortensen\'s own rclavicle frame has no gleno-humeral centre to scale by; '
                           'Fmax and mass Mortensen\'s'),
    'levator_scapulae': ([('NeckShoulder', 'levator_scap', None)],
                         'geometry: NeckShoulder levator_scap (Seth scapula = MoBL scapula frame); Fmax and mass Mortensen\'s'),
}
WRIST_NOTE = ('geometry: Wrist (Gonzalez et al. 1997, the wrist of Holzbaur 2005) %s, with its forearm in supination '
              'like ours; the DAS3 %s line mapping.csv names has its radius points turned about 90 deg (see '
              'pronator_teres); Fmax and mass DAS3\'s (Holzbaur 2005 values)')
for _k, _v in list(GEOMETRY.items()):
    if _v[1] is None:
        GEOMETRY[_k] = (_v[0], WRIST_NOTE % (_v[0][0][1], [r for r in MAPPING if r['muscle'] == _k][0]['line_muscle']))

# Pronators: our forearm pronates about its own long axis, through the elbow centre, between
# the mapped radius and ulna; a straight line from the medial epicondyle to the lateral radius
# then passes behind that axis and supinates (DAS3 keeps pronator teres in front of the radius
# with the wrap cylinder pron_t_cyl). One via point on the forearm, in front of its axis at the
# insertion's level, keeps the pronating moment (about +z in the zero posture, the right
# forearm's pronation).
FRONT_VIA = {
    'pronator_teres': 'via point added on the forearm, 1 mm under the skin in front of the forearm axis at the '
                      'insertion level, standing in for the wrap cylinder pron_t_cyl (without it the straight line '
                      'passes behind our pronation axis and supinates)',
    'pronator_quadratus': 'via point added on the forearm, 1 mm under the skin in front of the forearm axis at the '
                          'insertion level (the muscle crosses the front of the distal forearm; without it the line '
                          'from the medial epicondyle would not pronate about our forearm axis)',
}

PATELLA_NOTE = ('the three patella_r points are placed in the tibia frame at %g deg of knee flexion (our initial '
                'posture; Rajagopal\'s patellofemoral kinematics), not at 0 deg: fixed to the shank at full extension '
                'they would turn below the knee in the flexed fetus and leave about 1 mm of extension moment arm')

# Conditional points active at the model's default pose but not in our initial posture, where
# they would make the line wrong: name -> (indices in the line, reason)
DROP_POINTS = {
    'brachialis': ([1], 'ConditionalPathPoint active only for elbow_flex_r in [0, 0.813] rad, and our elbow starts at '
                        '110 deg: this humeral point lies on the elbow axis and, kept, made the line an elbow extensor '
                        'in the initial posture (-0.6 mm); the ulnar conditional point is kept (flexor at 0 and 110 deg)'),
}

# Ends moved to another of our segments: name -> {point index: segment}
MOVE = {'external_oblique': ({0: 'hip'},
                             'the lower end (E0_R9_r point 0, on the Cyclist Abdomen body: the linea alba 2 cm above the '
                             'ASIS level, 5 cm below L5/S1) put on the hip, whose front is our lower belly; on the stomach it '
                             'lay 12 mm below the stomach\'s skin'),
        'obliquus_capitis_inferior': ({1: 'head'},
                                      'the C1 (transverse process) end put on the head, expressed in the skull frame at the '
                                      'default pose: our head-neck ball joint stands for C0-C1-C2, and the atlas turns with the '
                                      'skull in axial rotation; C2 -> C1 would otherwise lie within our neck')}

# The six muscles no model has: points by hand. 'fetal' points are in our segment frames
# directly; 'adult' points are estimated in a model's frame next to that model's named
# attachments, then mapped like every other point.
HAND = {
    'iliocostalis_thoracis': dict(
        points=[('fetal', 'chest', (0.008, -0.017, 0.009), 'angles of ribs 7-12 (rib 9-10 level, a third of the way out, under the back skin)'),
                ('fetal', 'neck', (0.007, -0.003, 0.001), 'transverse process of C7 (its C7 slip; the rib 1-6 insertions would lie on the chest)')],
        pcsa=1.5, pcsa_note='adult PCSA 1.5 cm^2: estimate (a thin erector slip), no source',
        mass=('Mortensen', 'neck')),
    'spinalis': dict(
        points=[('fetal', 'stomach', (0.002, -0.019, 0.0105), 'spinous processes T11-L2 (the L1-L2 part, our stomach), beside the midline'),
                ('fetal', 'chest', (0.002, -0.019, 0.025), 'spinous processes T1-T8 (T4-T5 level)')],
        pcsa=1.0, pcsa_note='adult PCSA 1.0 cm^2: estimate (spinalis thoracis, a narrow band), no source',
        mass=('Cyclist', 'chest')),
    'subclavius': dict(
        points=[('fetal', 'chest', (0.0055, 0.019, 0.031), 'first rib at its costal cartilage, front of the upper chest'),
                ('fetal', 'shoulder_right', (0.009, 0.002, -0.002), 'subclavian groove, inferior surface of the middle third of the clavicle')],
        pcsa=2.0, pcsa_note='adult PCSA 2.0 cm^2: estimate (belly about 6 x 1.5 cm, fibres about 5 cm), no source',
        mass=('NeckShoulder', 'shoulder_right')),
    'obturator_internus': dict(
        points=[('adult', 'Hamner2010', 'pelvis', (-0.075, -0.098, 0.040),
                 'inner surface of the obturator membrane (the foramen below the acetabulum, between the pectineus, adductor and quadratus femoris origins, 1 cm medial of the outer surface)'),
                ('adult', 'Hamner2010', 'pelvis', (-0.115, -0.095, 0.065),
                 'lesser sciatic notch, where the tendon turns (between the gemelli origins gem_r and quad_fem_r)'),
                ('adult', 'Hamner2010', 'femur_r', (-0.012, -0.002, 0.045), 'medial surface of the greater trochanter, beside the gemelli insertion')],
        pcsa=3.76, pcsa_note='adult PCSA 3.76 cm^2: Parvaresh et al. 2019, BMC Musculoskelet Disord 20:611 (cadavers)',
        mass=('Hamner2010', 'thigh_right')),
    'obturator_externus': dict(
        points=[('adult', 'Hamner2010', 'pelvis', (-0.072, -0.100, 0.050), 'outer surface of the obturator membrane and the rami around it'),
                ('adult', 'Hamner2010', 'femur_r', (-0.012, -0.020, 0.025), 'under and behind the femoral neck, where it passes'),
                ('adult', 'Hamner2010', 'femur_r', (-0.020, -0.006, 0.040), 'trochanteric fossa')],
        pcsa=4.54, pcsa_note='adult PCSA 4.54 cm^2: Parvaresh et al. 2019, BMC Musculoskelet Disord 20:611 (cadavers)',
        mass=('Hamner2010', 'thigh_right')),
    'popliteus': dict(
        points=[('adult', 'Rajagopal2016', 'femur_r', (0.000, -0.410, 0.035), 'groove on the lateral surface of the lateral femoral condyle, below the epicondyle'),
                ('adult', 'Rajagopal2016', 'tibia_r', (-0.022, -0.060, -0.008), 'posterior surface of the tibia above the soleal line')],
        pcsa=3.6, pcsa_note=('adult PCSA 3.6 cm^2: estimate from its size (a triangle of sides 7.6, 6.2 and 11.9 cm, '
                             'Kim et al. 2010, Anat Cell Biol 43:165, about 0.6 cm thick, fibres about 3.5 cm)'),
        mass=('Rajagopal2016', 'shank_right')),
}


def adult_mass(model, seg):
    """Sum of the masses of the model's bodies our segment merges."""
    if model == 'Mortensen' and seg == 'chest':
        model = 'Cyclist'            # Mortensen's 'spine' is the rigid rest of the body (62.6 kg)
    return sum(float(BODIES[(m, b)]['mass']) for (m, b), s in BODY_SEGMENT.items()
               if m == model and s == seg and (m, b) in BODIES)


def specs():
    out = []
    for r in MAPPING:
        name = r['muscle']
        s = dict(name=name, group=r['group'], row=r, notes=[], dropped=[], wraps=r['line_wraps'])
        s['insertion'] = INSERTION[name]
        if r['source_model'] == 'none':
            h = HAND[name]
            s['hand'] = h
            s['fmax_adult'] = h['pcsa'] / PCSA_PER_N
            s['pcsa_adult'] = h['pcsa']
            s['mass_model'] = h['mass'][0]
            s['source'] = 'anatomical description, no model: ' + '; '.join(p[-1] for p in h['points'])
            s['notes'].append(h['pcsa_note'])
            s['points'] = []
            for p in h['points']:
                if p[0] == 'fetal':
                    s['points'].append(dict(fetal=True, seg=p[1], xyz=np.array(p[2]), label='by hand: ' + p[3]))
                else:
                    s['points'].append(dict(model=p[1], body=p[2], xyz=np.array(p[3]), label='by hand in %s %s: %s' % (p[1], p[2], p[4])))
            out.append(s)
            continue
        s['fmax_adult'] = float(r['sum_max_isometric_force_N'])
        s['pcsa_adult'] = s['fmax_adult'] * PCSA_PER_N
        s['mass_model'] = r['source_model']
        bundles = r['source_muscles'].split(';')
        s['source'] = '%s %s (%s)' % (r['source_model'], r['line_muscle'],
                                     'one line' if len(bundles) == 1 else 'Fmax of %d bundles: %s' % (len(bundles), ', '.join(bundles)))
        if name in GEOMETRY:
            lines, note = GEOMETRY[name]
            pts, geo, wr = [], [], set()
            for ent in lines:
                if ent[0] == 'fetal':
                    pts.append(dict(fetal=True, seg=ent[1], xyz=np.array(ent[2], float), label=ent[3]))
                    geo.append('a point by hand on %s' % ent[1])
                    continue
                m, mu, keep = ent
                p, d = path_of(m, mu, keep)
                if keep is not None:
                    p.sort(key=lambda q: keep.index(int(re.search(r'\[(\d+)\]', q['label']).group(1))))
                pts += p
                s['dropped'] += d
                geo.append('%s %s%s' % (m, mu, '' if keep is None else ' points ' + '/'.join(map(str, keep))))
                if MUSCLES[(m, mu)]['wrap_objects']:
                    wr.add(MUSCLES[(m, mu)]['wrap_objects'])
            if name in DROP_POINTS:
                idx, why = DROP_POINTS[name]
                s['dropped'] += [pts[i]['label'] + ': ' + why for i in idx]
                pts = [q for i, q in enumerate(pts) if i not in idx]
            s['points'] = pts
            s['notes'].append(note)
            s['geometry'] = ', '.join(geo)
            s['wraps'] = ';'.join(sorted(wr))
        else:
            s['points'], s['dropped'] = path_of(r['source_model'], r['line_muscle'])
            if name in DROP_POINTS:
                idx, why = DROP_POINTS[name]
                s['dropped'] += [s['points'][i]['label'] + ': ' + why for i in idx]
                s['points'] = [q for i, q in enumerate(s['points']) if i not in idx]
        if any(p.get('body') == 'patella_r' for p in s['points']):
            s['notes'].append(PATELLA_NOTE % KNEE_INITIAL_DEG)
        if name in MOVE:
            for k, seg in MOVE[name][0].items():
                s['points'][k]['seg'] = seg
            s['notes'].append(MOVE[name][1])
        out.append(s)
    return out


# ----------------------------------------------------------------------------- mapping

_PATELLA = []


def patella_in_tibia():
    """Pose of Rajagopal's patella_r in tibia_r at our initial knee flexion (the patellofemoral
    joint and its coupler evaluated by tools/opensim_extract.py's Model on Rajagopal2016.osim;
    stored in patella_in_tibia.csv), not at the model's default (0 deg): a patella fixed to the
    shank at full extension sits above the knee and, with the knee at 110 deg, turns to below
    it, leaving the quadriceps a moment arm of about 1 mm instead of 4."""
    if not _PATELLA:
        with open(os.path.join(HERE, 'patella_in_tibia.csv')) as f:
            rows = [r for r in csv.reader(line for line in f if not line.startswith('#'))]
        v = [float(x) for x in rows[1]]
        _PATELLA.append(X(np.array(v[:9]).reshape(3, 3), np.array(v[9:])))
    return _PATELLA[0]


KNEE_INITIAL_DEG = -SEGS['shank_right']['initial']['angles_deg'][0]   # 110 (our knee angle is negative in flexion)
KNEE_IN_THIGH = np.array(SEGS['shank_right']['joint_frame']['position'], float)



def resolve(p, s):
    """Fill in the point's segment, its group and reference-frame position (adult), and its
    position in our segment frame before the skin check."""
    if p.get('fetal'):
        p['fetal_raw'] = p['xyz'].copy()
        return p
    model, body = p['model'], p['body']
    if (model, body) in SUBST:
        p['subst'] = SUBST[(model, body)]
        model, body = SUBST[(model, body)]
    p['frame_model'], p['frame_body'] = model, body
    seg = p.get('seg') or BODY_SEGMENT[(model, body)]
    p['seg'] = seg
    g = group(model, seg)
    p['group'] = g
    p['ref_xyz'] = pose_in(model, body, g.ref)(p['xyz'])
    if (model, body) == ('Rajagopal2016', 'patella_r'):
        p['ref_xyz'] = patella_in_tibia()(p['xyz'])
        p['no_adult'] = True
    p['about_hip'] = seg == 'hip' and subtree_has('thigh_right', s['insertion'])
    p['about_gh'] = seg == 'shoulder_right' and subtree_has('upper_arm_right', s['insertion'])
    if p['about_gh']:
        # Shoulder points of muscles that cross the gleno-humeral joint: relative to the GH
        # centre in the humerus's (upper arm group's) orientation at the default pose (the arm
        # hanging), anchored at our GH joint, with the shoulder's scale: the aligned girdle
        # frame is yawed about 23 deg against the humerus (the clavicle runs back), which
        # would swing the coracoid and the scapular fossae behind the GH.
        gu = group(model, 'upper_arm_right')
        pu = pose_in(model, body, gu.ref)(p['xyz'])
        p['fetal_raw'] = our_joint_pos('upper_arm_right') + g.S * (gu.M @ gu.A @ (pu - gu.c))
    else:
        p['fetal_raw'] = to_ours(g, p['ref_xyz'], p['about_hip'])
    return p


def process(s):
    s['wrap_list'] = [wrap_name(w) for w in s['wraps'].split(';') if w in modelled_wraps()] if s['wraps'] else []
    pts = [resolve(dict(p), s) for p in s['points']]
    # anatomical direction: the insertion last
    if pts[0]['seg'] == s['insertion'] and pts[-1]['seg'] != s['insertion']:
        pts.reverse()
        s['reversed'] = True
    if pts[-1]['seg'] != s['insertion']:
        raise ValueError('%s: path ends on %s, not %s' % (s['name'], pts[-1]['seg'], s['insertion']))
    chain = our_chain(pts[0]['seg'], pts[-1]['seg'])
    if len(chain) < 2:
        raise ValueError('%s: both ends on %s' % (s['name'], chain[0]))
    keep = [pts[0]]
    for p in pts[1:-1]:
        if p['seg'] in chain:
            keep.append(p)
        else:
            s['dropped'].append('%s: on %s, off the chain %s' % (p['label'], p['seg'], ' - '.join(chain)))
    keep.append(pts[-1])
    for p in keep:
        if p.get('body') == 'patella_r' and OPTIONS['patella_on_thigh']:
            # study (--patella-on-thigh): the shank-frame point at our initial knee angle,
            # carried into the thigh frame
            a = math.radians(-KNEE_INITIAL_DEG)
            Rx = np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])
            p['fetal_raw'] = KNEE_IN_THIGH + Rx @ p['fetal_raw']
            p['seg'] = 'thigh_right'
    s['chain'] = chain
    worst = 0.0
    for p in keep:
        q = p['fetal_raw'].copy()
        p['clamped'] = False
        if p['seg'] in MIDLINE and q[0] < 0:
            p['clamped'] = -q[0]
            q[0] = 0.0
        d, surf, n = SKIN[p['seg']].nearest(q)
        p['outside'] = d
        if d > 0:
            q = surf - PULL_IN * n
            if p['seg'] in MIDLINE and q[0] < 0:
                q[0] = 0.0
        p['fetal'] = q
        worst = max(worst, d)
    s['worst_outside'] = worst
    if s['name'] in FRONT_VIA:
        # a via point standing in for the wrap: in front of our forearm's axis at the
        # insertion's level, 1 mm under the skin (FRONT_VIA)
        ins = keep[-1]
        r = SKINS[ins['seg']]['radius']
        v = dict(seg=ins['seg'], fetal=np.array([0.0, r - 0.001, ins['fetal'][2]]), outside=-0.001, clamped=False,
                 label='via point in front of the forearm axis standing in for the wrap cylinder (see note)')
        v['fetal_raw'] = v['fetal'].copy()
        keep.insert(1, v)
        s['notes'].append(FRONT_VIA[s['name']])
    s['pts'] = keep
    # PCSA
    s['m_adult'] = adult_mass(s['mass_model'], s['insertion'])
    s['mass_src'] = s['mass_model']
    if s['mass_model'] == 'Mortensen' and s['insertion'] == 'chest':
        s['mass_src'] = 'Cyclist'
        s['notes'].append('adult chest mass: the Cyclist thorax (15.26 kg), Mortensen\'s "spine" (62.6 kg) being the rigid rest of the body')
    return s


def fetal_masses(fetalsim, scenario):
    out = subprocess.run([fetalsim, 'info', scenario], capture_output=True, text=True, timeout=600)
    if out.returncode != 0:
        raise RuntimeError('fetalsim info %s: %s' % (scenario, out.stderr.strip()[-400:]))
    m = {}
    for line in out.stdout.splitlines():
        k = re.match(r'^  (\S+)\s+on (\S+)\s+\S+\s+m ([0-9.eE+-]+)', line)
        if k:
            m[k.group(1)] = float(k.group(3))
    return m, out.stdout


# ----------------------------------------------------------------------------- moment arms

def joints_between(a, b):
    """The joints (named by their child segment) on the tree path between segments a and b."""
    ch = our_chain(a, b)
    out = []
    for x, y in zip(ch, ch[1:]):
        out.append(y if our_parent(y) == x else x)
    return out


def moment_arms(s):
    """Per crossed joint: the moment (m, per unit tension) on the joint's child side about
    the joint centre, fetal in the zero posture and adult at the default pose, both in our
    axes (x: right, y: forward, z: up); None for the adult where the piece joins two models."""
    res = []
    P = s['pts']
    for a, b in zip(P, P[1:]):
        if a['seg'] == b['seg']:
            continue
        for J in joints_between(a['seg'], b['seg']):
            ys, os_ = (a, b) if subtree_has(J, a['seg']) else (b, a)
            c = our_origin_zero(J)
            pf = our_origin_zero(ys['seg']) + ys['fetal']
            qf = our_origin_zero(os_['seg']) + os_['fetal']
            u = (qf - pf) / np.linalg.norm(qf - pf)
            mf = np.cross(pf - c, u)
            ma = None
            if ('group' in ys and 'group' in os_ and ys['frame_model'] == os_['frame_model'] and 'subst' not in ys
                    and 'subst' not in os_ and not ys.get('no_adult') and not os_.get('no_adult')):
                model = ys['model']
                # the adult joint centre: the proximal centre of J's group in this model
                try:
                    gJ = group(model, J)
                    gref = gJ
                    py = pose_in(model, ys['body'], gJ.ref)(ys['xyz'])
                    po = pose_in(model, os_['body'], gJ.ref)(os_['xyz'])
                    if GROUP_DEFS[(model, J)][2] == 'anchor':
                        raise KeyError
                    pa, qa = adult_to_axes(gref, py), adult_to_axes(gref, po)
                    ua = (qa - pa) / np.linalg.norm(qa - pa)
                    ma = np.cross(pa, ua)
                except (KeyError, ValueError):     # no such adult group, or a pose the extractor lacks
                    ma = None
            res.append((J, mf, ma))
    return res


# ----------------------------------------------------------------------------- output

def write_adult_arms(S, path):
    """The adult models' moment-arm vectors per crossed joint (summed over the pieces that
    cross it), in our axes, m per unit tension on the joint's child side at the model's default
    pose: the reference tests/scenarios/test_muscle_table.cc checks the fetal table's signs
    against. Joints without an adult counterpart are left out."""
    with open(path, 'w') as f:
        f.write('# Adult moment-arm vectors (m per unit tension, our axes x right, y forward, z up; on the joint\'s child\n'
                '# side, about the joint centre, at the source model\'s default pose), written by tools/opensim_muscles.py\n')
        f.write('muscle,joint_child,x,y,z\n')
        for s in S:
            acc = {}
            for J, mf, ma in s['arms0']:
                if ma is None:
                    continue
                acc[J] = acc.get(J, np.zeros(3)) + ma
            for J, v in acc.items():
                f.write('%s%s,%s,%.6e,%.6e,%.6e\n' % (s['name'], RIGHT, J, v[0], v[1], v[2]))

GROUP_ORDER = ['neck', 'trunk', 'shoulder_girdle', 'glenohumeral', 'elbow_forearm', 'wrist', 'hip', 'knee', 'ankle']
SEG_DESC = {'hip': 'pelvis', 'stomach': 'lumbar spine', 'chest': 'thorax', 'neck': 'cervical spine', 'head': 'skull',
            'shoulder_right': 'clavicle + scapula', 'upper_arm_right': 'humerus', 'forearm_right': 'ulna + radius',
            'hand_right': 'hand', 'thigh_right': 'femur', 'shank_right': 'tibia (+ patella)', 'foot_right': 'talus + calcaneus + toes'}


def fnum(v):
    v = 0.0 if abs(v) < 5e-7 else v
    return '%.6f' % v


def fpt(seg, q):
    return '{ segment = "%s", position = [%s] }' % (seg, ', '.join(fnum(c) for c in q))


def point_name(k, n):
    return 'origin' if k == 0 else 'insertion' if k == n - 1 else 'via %d' % k


def muscle_comments(s):
    c = []
    r = s['row']
    c.append('source: %s' % s['source'])
    if s.get('geometry') and not any(n.startswith('geometry') for n in s['notes']):
        c.append('geometry from %s' % s['geometry'])
    for n in s['notes']:
        c.append(n)
    c.append('adult Fmax %.1f N -> PCSA %.3f cm^2; insertion segment %s: adult %.4g kg (%s %s), fetal %.4g kg '
             '-> x(m ratio)^(2/3) = %.4f' % (s['fmax_adult'], s['pcsa_adult'], s['insertion'], s['m_adult'], s['mass_model'],
                                              SEG_DESC.get(s['insertion'], ''), s['m_fetal'], s['factor']))
    c[-1] = c[-1].replace('(%s %s)' % (s['mass_model'], SEG_DESC.get(s['insertion'], '')), '(%s %s)' % (s['mass_src'], SEG_DESC.get(s['insertion'], '')))
    if s.get('reversed'):
        c.append('path reversed: the source lists the insertion first')
    for d in s['dropped']:
        c.append('dropped: ' + d)
    n = len(s['pts'])
    moved = []
    for k, p in enumerate(s['pts']):
        if p.get('clamped'):
            moved.append('%s x clamped to 0 (was %.2f mm left of the midline)' % (point_name(k, n), 1e3 * p['clamped']))
        if p['outside'] > 0:
            moved.append('%s was %.1f mm outside the %s skin: pulled to 0.5 mm inside' % (point_name(k, n), 1e3 * p['outside'], p['seg']))
    if moved:
        c.append('; '.join(moved))
    else:
        c.append('all points inside the skin (the nearest %.1f mm under it)' % (-1e3 * max(p['outside'] for p in s['pts'])))
    if s['wraps']:
        src = s['wraps'].split(';')
        used = [w for w in src if w in modelled_wraps()]
        rest = [w for w in src if w not in modelled_wraps()]
        if used:
            c.append('wraps over %s (the source\'s %s, rule 8)' % (', '.join(wrap_name(w) for w in used), ', '.join(used)))
        if rest:
            c.append('wrap objects in the source (not modelled): ' + ', '.join(rest))
    return c


def wrap_text(line, width=100, prefix='# '):
    words, out, cur = line.split(' '), [], prefix
    for w in words:
        if len(cur) + len(w) + 1 > width and cur.strip() != '#':
            out.append(cur.rstrip())
            cur = prefix + '  '
        cur += w + ' '
    out.append(cur.rstrip())
    return out


HEADER = """# Fetal muscle table, right side (MODEL.md 4.5: 99 muscles per side, 9 groups), mirrored to the
# left by the model compiler (mirror = true). Preset mori2010 (body.toml's masses, M10 Table I);
# muscles_gw20.toml overrides the PCSA for the gw20 preset (include it after this file).
# Generated by `/usr/bin/python3 tools/opensim_muscles.py` (do not edit by hand; the rules
# are at the top of that script and in SCALING.md, the per-muscle checks in geometry_check.md)
# from adult OpenSim models (models/fetus/opensim/SOURCES.md: files, commits and papers):
#   Rajagopal et al. 2016 (hip, knee, ankle), Hamner et al. 2010 (gemelli, quadratus femoris,
#   pectineus), Mortensen et al. 2018 head-neck model (neck), Seth et al. 2019 thoracoscapular
#   shoulder in the Soroka neck-and-shoulder model (shoulder girdle, latissimus dorsi), the
#   Wilkinson full-body cyclist model (Christophy/Bruno lumbar spine and torso, Saul et al. 2015
#   MoBL-ARMS arm: trunk, gleno-humeral, elbow), the DAS3 arm model (Blana et al.; pronators),
#   Gonzalez et al. 1997 wrist model (wrist muscles, geometry) with Holzbaur et al. 2005 forces.
# Six muscles no model has are placed by hand ("anatomical description, no model").
# Positions in metres in each segment's own frame (x right, y forward, z up in the zero posture);
# PCSA in cm^2 (Fmax = 9.8 * 6.3 * PCSA, MODEL.md 4.2); l0 = the path length in the initial
# posture (the default). Each muscle's comment gives its source line, the Fmax and masses of
# its PCSA, the points pulled inside the skin and the source's wrap objects (not modelled).
"""


def axis_angle_deg(d):
    """The rotation that takes z onto d, as [axis, angle in degrees]."""
    z = np.array([0.0, 0.0, 1.0])
    a = np.cross(z, d)
    n = np.linalg.norm(a)
    if n < 1e-12:
        return [1.0, 0.0, 0.0, 0.0 if d[2] > 0 else 180.0]
    return list(a / n) + [math.degrees(math.atan2(n, float(z @ d)))]


def write_wraps(out):
    out.append('\n# ==== wrapping surfaces (rule 8 of tools/opensim_muscles.py): Rajagopal 2016\'s knee cylinders\n')
    for obj in KNEE_WRAPS:
        w = map_wrap(obj)
        out.append('[[wrap]]')
        out.append('name = "%s"' % w['name'])
        out.append('segment = "%s"' % w['seg'])
        out.append('shape = "cylinder"')
        out.append('radius = %s' % fnum(w['radius']))
        out.append('position = [%s]' % ', '.join(fnum(c) for c in w['centre']))
        out.append('axis_angle_deg = [%s]  # the cylinder\'s axis (its z): [%s] in the segment' % (
            ', '.join('%.6f' % v for v in axis_angle_deg(w['axis'])), ', '.join('%.4f' % v for v in w['axis'])))
        out.append('mirror = true')
        out += wrap_text('source: Rajagopal2016 %s (%s, quadrant "%s"), radius %.4g m x sqrt(%.4f x %.4f)' % (
            obj, 'WrapCylinder', w['quadrant'], w['r_adult'], w['s'][0], w['s'][1]))
        out.append('')


def write_muscles(S, path):
    out = [HEADER]
    if modelled_wraps():
        write_wraps(out)
    for gname in GROUP_ORDER:
        out.append('\n# ==== %s\n' % gname)
        for s in [x for x in S if x['group'] == gname]:
            out.append('[[muscle]]')
            out.append('name = "%s%s"' % (s['name'], RIGHT))
            out.append('side = "right"')
            out.append('group = "%s"' % gname)
            out.append('mirror = true')
            out.append('pcsa_cm2 = %.5g' % s['pcsa_mori'])
            P = s['pts']
            out.append('origin = ' + fpt(P[0]['seg'], P[0]['fetal']))
            if len(P) > 2:
                out.append('via = [')
                for p in P[1:-1]:
                    out.append('  ' + fpt(p['seg'], p['fetal']) + ',')
                out.append(']')
            out.append('insertion = ' + fpt(P[-1]['seg'], P[-1]['fetal']))
            if s['wrap_list']:
                out.append('wrap = [%s]' % ', '.join('"%s"' % w for w in s['wrap_list']))
            for line in muscle_comments(s):
                out += wrap_text(line)
            out.append('')
    with open(path, 'w') as f:
        f.write('\n'.join(out))


def write_gw20(S, path):
    out = ["""# PCSA of the right-side muscles for the gw20 preset (models/fetus/gw20.toml: body.toml's geometry
# at 1050 kg/m^3): the same adult PCSA as muscles.toml scaled by (m_fetal / m_adult)^(2/3) with
# the gw20 segment masses `fetalsim info` prints for a scenario with model.file = gw20.toml.
# Include after muscles.toml: entries merge by name, so this file changes only pcsa_cm2 (the
# mirrored left copies follow). Generated by `/usr/bin/python3 tools/opensim_muscles.py`.
"""]
    for gname in GROUP_ORDER:
        out.append('# ---- %s' % gname)
        for s in [x for x in S if x['group'] == gname]:
            out.append('[[muscle]]')
            out.append('name = "%s%s"' % (s['name'], RIGHT))
            out.append('pcsa_cm2 = %.5g   # insertion %s %.4g kg: x%.4f' % (s['pcsa_gw20'], s['insertion'], s['m_gw20'], s['factor_gw20']))
        out.append('')
    with open(path, 'w') as f:
        f.write('\n'.join(out))


def wrapped_muscles(S):
    rows = []
    for s in S:
        if s['wraps']:
            rows.append((s['group'], s['name'], s['source'].split(' (')[0] if not s.get('geometry') else s['geometry'], s['wraps'].replace(';', ', ')))
    return rows


def write_scaling(S, path):
    L = ['# Scaling rules of the fetal muscle table',
         '',
         'Generated by `/usr/bin/python3 tools/opensim_muscles.py` with models/fetus/muscles.toml; the same rules are the',
         'comment block at the top of that script. Adult geometry: `bodies.csv`, `path_points.csv` (extracted from the',
         '.osim files named in models/fetus/opensim/SOURCES.md); fetal body: models/fetus/body.toml.',
         '']
    doc = __doc__.split('RULES (also in docs/muscle_table/SCALING.md, with the numbers)\n--------------------------------------------------------------\n')[1]
    L.append('## Rules\n')
    L.append('```')
    L.append(doc.rstrip())
    L.append('```')
    L.append('')
    L.append('## Adult widths (transverse scales)\n')
    L.append('ANSUR 1988 men, means quoted from memory (about ±5 %; C. C. Gordon et al. 1989, Natick TR-89/044):\n')
    L.append('| measure | mm |')
    L.append('|---|---|')
    for k, v in ANSUR.items():
        L.append('| %s | %d |' % (k, v))
    L.append('')
    L.append('| segment | our skin | adult | transverse scale (x, y[, z]) |')
    L.append('|---|---|---|---|')
    desc = {
        'stomach': ('superellipsoid semi-axes 0.025, 0.022', 'half waist breadth, half waist depth'),
        'chest': ('superellipsoid semi-axes 0.026, 0.021', 'half chest breadth, half chest depth'),
        'hip': ('superellipsoid semi-axis y 0.018; x from the joints', 'half buttock depth; x: hip-centre half spacing (model)'),
        'neck': ('capsule r 0.012', 'neck circumference / 2 pi'),
        'upper_arm_right': ('capsule r 0.006', 'mean of axillary arm and elbow circumference / 2 pi'),
        'forearm_right': ('capsule r 0.005', 'mean of forearm and wrist circumference / 2 pi'),
        'thigh_right': ('capsule r 0.008', 'mean of thigh and lower thigh circumference / 2 pi'),
        'shank_right': ('capsule r 0.006', 'mean of calf and ankle circumference / 2 pi'),
        'head': ('ellipsoid 0.023, 0.033, 0.029', 'half head breadth, half head length, half vertex-menton'),
        'hand_right': ('ellipsoid 0.006, 0.0025, length 0.023', 'half hand breadth, half hand thickness, hand length'),
        'foot_right': ('ellipsoid 0.006, length 0.033, ankle-sole 0.008', 'half foot breadth, foot length, ankle joint height'),
    }
    for k, (a, b) in desc.items():
        t = TRANS[k]
        L.append('| %s | %s | %s | %s |' % (k, a, b, ', '.join('-' if v is None else '%.4f' % v for v in t)))
    L.append('')
    L.append('## Per model and segment: reference body, proximal centre, alignment, scale\n')
    L.append('S = (x, y, z) in our axes; the long axis is z (limbs, trunk, neck) or x (shoulder). Alignment = the angle of A.')
    L.append('Where the model has the distal joint, its mapped centre is listed (it lands on ours by construction, except the')
    L.append('sterno-clavicular joints, which are not on the chest\'s long axis).\n')
    L.append('| model | segment | reference | proximal centre (ref frame, m) | adult length (m) | alignment (deg) | S | mapped distal centres (m) |')
    L.append('|---|---|---|---|---|---|---|---|')
    for (m, seg) in sorted(_GROUPS):
        g = _GROUPS[(m, seg)]
        ang = math.degrees(math.acos(max(-1, min(1, (np.trace(g.A) - 1) / 2))))
        dist = ''
        if hasattr(g, 'distal'):
            dist = '; '.join('%s (%s)' % (j, ', '.join('%.4f' % v for v in to_ours(g, c))) for j, c in g.distal.items())
        if seg == 'chest':
            scj = {'Cyclist': 'sterR_clavR_jnt', 'NeckShoulder': 'sternoclavicular', 'Mortensen': 'rclaviclejnt'}.get(m)
            if scj:
                q = to_ours(g, joint_centre(m, scj, g.ref))
                dist += ('; ' if dist else '') + 'SC (%s) vs ours (0.012, 0, 0.034)' % ', '.join('%.4f' % v for v in q)
        extra = ' (' + '; '.join(g.notes) + ')' if g.notes else ''
        L.append('| %s | %s | %s | %s | %s | %.1f | %s | %s |' % (
            m, seg, g.ref + extra, ', '.join('%.4f' % v for v in g.c), '-' if g.L_adult is None else '%.4f' % g.L_adult, ang,
            ', '.join('%.4f' % v for v in g.S), dist))
    L.append('')
    L.append('Notes: the hip rows use no rotation (the pelvis stays upright); the adult lumbar joint lies %s m (Rajagopal2016), '
             '%s m (Hamner2010) and %s m (Cyclist) behind the hip centres, ours directly above them, so hip points of muscles '
             'that cross the hip joint are placed relative to the hip centre (mapped exactly onto our thigh joint) and those of '
             'trunk muscles relative to the lumbar joint. Shoulder points of muscles that cross the gleno-humeral joint are placed '
             'relative to the GH centre in the humerus orientation (the aligned girdle frame is yawed against the humerus); '
             'the girdle muscles\' shoulder points relative to the sterno-clavicular joint in the aligned girdle frame. '
             'The mapped adult sterno-clavicular joint lies 7-9 mm medial and 6-13 mm in front of our shoulder joint '
             '(our girdle starts 12 mm from the midline in the chest\'s mid-depth): the chest ends of chest-shoulder muscles '
             'keep their place on the thorax, not their distance from the joint.' % (
                 '%.3f' % group('Rajagopal2016', 'hip').ap_offset, '%.3f' % group('Hamner2010', 'hip').ap_offset,
                 '%.3f' % group('Cyclist', 'hip').ap_offset))
    L.append('')
    L.append('## Source lines that use wrap objects (not modelled)\n')
    L.append('| group | muscle | line | wrap objects |')
    L.append('|---|---|---|---|')
    for g_, n, src, w in wrapped_muscles(S):
        L.append('| %s | %s | %s | %s |' % (g_, n, src, w))
    L.append('')
    L.append('Pronator teres and pronator quadratus get one via point in front of the forearm axis in place of their wrap '
             '(see the script, FRONT_VIA): without it their straight lines pass behind our pronation axis and supinate.')
    with open(path, 'w') as f:
        f.write('\n'.join(L) + '\n')


def parse_info_muscles(text):
    res, cur = {}, None
    for line in text.splitlines():
        m = re.match(r'^    muscle (\S+)\s+(\S+)\s+Fmax ([0-9.eE+-]+)\s+N\s+L0 ([0-9.eE+-]+) m', line)
        if m:
            cur = m.group(1)
            res[cur] = dict(fmax=float(m.group(3)), l0=float(m.group(4)), arms=[])
            continue
        m = re.match(r'^      moment arms:(.*)$', line)
        if m and cur:
            for a, v in re.findall(r'(\S+) ([+-][0-9.]+)', m.group(1)):
                res[cur]['arms'].append((a, float(v)))
    return res


def write_check(S, info_mori, info_gw20, path, info_err):
    L = ['# Geometry and force check of models/fetus/muscles.toml', '',
         'Generated by `/usr/bin/python3 tools/opensim_muscles.py`. Per muscle (right side): fetal PCSA and Fmax for',
         'both presets; the largest distance a mapped point lay outside its segment\'s skin before it was pulled in; the',
         'path length L0 and moment arms in the initial posture from `fetalsim info` on a model of tpd.toml +',
         'muscles.toml and on one of gw20.toml + muscles.toml + muscles_gw20.toml; and the moment arm',
         'vectors per crossed joint in the zero posture (fetal) next to the adult model\'s at its default pose (both in',
         'our axes x right, y forward, z up, per unit tension, on the joint\'s child side; x = flexion-extension axis).', '']
    if info_err:
        L += ['**fetalsim info failed:** ' + info_err, '']
    for gname in GROUP_ORDER:
        L.append('## %s\n' % gname)
        L.append('| muscle | PCSA mori2010 (cm^2) | Fmax mori2010 (N) | PCSA gw20 | Fmax gw20 (N) | max outside (mm) | L0 (mm) | moment arms, initial posture (mm) |')
        L.append('|---|---|---|---|---|---|---|---|')
        for s in [x for x in S if x['group'] == gname]:
            nm = s['name'] + RIGHT
            im = info_mori.get(nm, {})
            arms = ', '.join('%s %+.2f' % (a.replace(RIGHT, '').replace('.rate_', '.'), v) for a, v in im.get('arms', []))
            L.append('| %s | %.4g | %.3g | %.4g | %.3g | %.1f | %s | %s |' % (
                s['name'], s['pcsa_mori'], s['pcsa_mori'] / PCSA_PER_N, s['pcsa_gw20'], s['pcsa_gw20'] / PCSA_PER_N,
                max(0.0, 1e3 * s['worst_outside']), '%.2f' % (1e3 * im['l0']) if im else '-', arms or '-'))
        L.append('')
        L.append('Zero-posture moment arms (mm), fetal vs adult; "flip" marks a component that is at least 30 % of the')
        L.append('adult vector\'s largest and has the other sign in the fetus, "lost" one that falls below 10 % of the fetal largest:\n')
        L.append('| muscle | joint (child segment) | fetal (x, y, z) | adult (x, y, z) | fetal/adult norm | check |')
        L.append('|---|---|---|---|---|---|')
        for s in [x for x in S if x['group'] == gname]:
            for J, mf, ma in s['arms0']:
                if ma is None:
                    L.append('| %s | %s | %s | n/a | | |' % (s['name'], J, ', '.join('%.2f' % (1e3 * v) for v in mf)))
                    continue
                big = np.abs(ma) > 0.3 * np.abs(ma).max()
                flip = [c for k, c in enumerate('xyz') if big[k] and np.sign(ma[k]) != np.sign(mf[k]) and abs(mf[k]) > 0.1 * np.abs(mf).max()]
                lost = [c for k, c in enumerate('xyz') if big[k] and abs(mf[k]) <= 0.1 * np.abs(mf).max()]
                chk = ' '.join((['flip ' + ''.join(flip)] if flip else []) + (['lost ' + ''.join(lost)] if lost else []))
                L.append('| %s | %s | %s | %s | %.3f | %s |' % (s['name'], J, ', '.join('%.2f' % (1e3 * v) for v in mf),
                                                            ', '.join('%.2f' % (1e3 * v) for v in ma), np.linalg.norm(mf) / np.linalg.norm(ma), chk))
        L.append('')
    L.append('## Points pulled inside the skin\n')
    L.append('| muscle | point | segment | outside (mm) | mapped (mm) | final (mm) |')
    L.append('|---|---|---|---|---|---|')
    for s in S:
        n = len(s['pts'])
        for k, p in enumerate(s['pts']):
            if p['outside'] > 0:
                L.append('| %s | %s | %s | %.1f | %s | %s |' % (s['name'], point_name(k, n), p['seg'], 1e3 * p['outside'],
                                                              ', '.join('%.1f' % (1e3 * v) for v in p['fetal_raw']),
                                                              ', '.join('%.1f' % (1e3 * v) for v in p['fetal'])))
    with open(path, 'w') as f:
        f.write('\n'.join(L) + '\n')


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--fetalsim', default=os.path.join(ROOT, 'build', 'fetalsim'))
    ap.add_argument('--no-check', action='store_true', help='skip the fetalsim info run on the written table')
    ap.add_argument('--knee-wraps', action='store_true', help='rule 8: the knee cylinders (a study; needs --out)')
    ap.add_argument('--patella-on-thigh', action='store_true', help='the patella on the thigh (a study; needs --out)')
    ap.add_argument('--out', help='write the tables, docs and a model.toml that uses them into this folder instead')
    a = ap.parse_args()
    if (a.knee_wraps or a.patella_on_thigh) and not a.out:
        ap.error('--knee-wraps and --patella-on-thigh are studies: give --out DIR')
    OPTIONS['knee_wraps'], OPTIONS['patella_on_thigh'] = a.knee_wraps, a.patella_on_thigh
    import tempfile
    out_dir, doc_dir, tmp = MODEL_DIR, DOC_DIR, tempfile.mkdtemp(prefix='opensim_muscles_')
    if a.out:
        out_dir = doc_dir = os.path.abspath(a.out)
        os.makedirs(out_dir, exist_ok=True)
        with open(os.path.join(out_dir, 'model.toml'), 'w') as f:
            f.write('# the fetus (tpd.toml) with this folder\'s muscle table, for tools/muscle_ranges.py\n'
                    'extends = "%s"\ninclude = ["muscles.toml"]\n' % os.path.join(MODEL_DIR, 'tpd.toml'))
    os.makedirs(doc_dir, exist_ok=True)
    scen = {}
    for preset, model in (('mori2010', 'tpd.toml'), ('gw20', 'gw20.toml')):
        scen[preset] = os.path.join(tmp, 'masses_%s.toml' % preset)
        with open(scen[preset], 'w') as f:
            f.write('[model]\nfile = "%s"\n' % os.path.join(MODEL_DIR, model))
    m_mori, _ = fetal_masses(a.fetalsim, scen['mori2010'])
    m_gw20, _ = fetal_masses(a.fetalsim, scen['gw20'])
    S = [process(s) for s in specs()]
    for s in S:
        s['m_fetal'], s['m_gw20'] = m_mori[s['insertion']], m_gw20[s['insertion']]
        s['factor'] = (s['m_fetal'] / s['m_adult']) ** (2 / 3)
        s['factor_gw20'] = (s['m_gw20'] / s['m_adult']) ** (2 / 3)
        s['pcsa_mori'] = s['pcsa_adult'] * s['factor']
        s['pcsa_gw20'] = s['pcsa_adult'] * s['factor_gw20']
        s['arms0'] = moment_arms(s)
    assert len(S) == 99 and len({s['name'] for s in S}) == 99
    write_muscles(S, os.path.join(out_dir, 'muscles.toml'))
    write_gw20(S, os.path.join(out_dir, 'muscles_gw20.toml'))
    write_scaling(S, os.path.join(doc_dir, 'SCALING.md'))
    write_adult_arms(S, os.path.join(out_dir if a.out else HERE, 'adult_moment_arms.csv'))
    info = {'mori2010': {}, 'gw20': {}}
    err = ''
    if not a.no_check:
        for preset, base, inc in (('mori2010', 'tpd.toml', ['muscles.toml']), ('gw20', 'gw20.toml', ['muscles.toml', 'muscles_gw20.toml'])):
            mf = os.path.join(tmp, 'check_%s_model.toml' % preset)
            with open(mf, 'w') as f:
                f.write('extends = "%s"\ninclude = [%s]\n' % (os.path.join(MODEL_DIR, base),
                                                            ', '.join('"%s"' % os.path.join(out_dir, i) for i in inc)))
            sf = os.path.join(tmp, 'check_%s.toml' % preset)
            with open(sf, 'w') as f:
                f.write('[model]\nfile = "%s"\n' % mf)
            r = subprocess.run([a.fetalsim, 'info', sf], capture_output=True, text=True, timeout=600)
            with open(os.path.join(tmp, 'check_%s_info.txt' % preset), 'w') as f:
                f.write(r.stdout + r.stderr)
            if r.returncode != 0:
                err += '%s: %s ' % (preset, r.stderr.strip()[-500:])
            else:
                info[preset] = parse_info_muscles(r.stdout)
                n = len(info[preset])
                if n != 198:
                    err += '%s: %d muscles built, not 198. ' % (preset, n)
                for s in S:      # the compiler's Fmax must be ours
                    key = 'pcsa_mori' if preset == 'mori2010' else 'pcsa_gw20'
                    got = info[preset].get(s['name'] + RIGHT, {}).get('fmax')
                    if got is None or abs(got - s[key] / PCSA_PER_N) > 1e-3 * max(1.0, got):
                        err += '%s: %s Fmax %s != %.4g. ' % (preset, s['name'], got, s[key] / PCSA_PER_N)
    write_check(S, info['mori2010'], info['gw20'], os.path.join(doc_dir, 'geometry_check.md'), err)
    print('wrote %s/{muscles.toml, muscles_gw20.toml} and %s/{SCALING.md, geometry_check.md}: %d muscles per side%s' % (
        out_dir, doc_dir, len(S), '; CHECK FAILED: ' + err if err else ('' if a.no_check else '; fetalsim info builds 198 muscles')))
    return 1 if err else 0


if __name__ == '__main__':
    sys.exit(main())
