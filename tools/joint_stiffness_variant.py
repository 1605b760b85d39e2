#!/usr/bin/python3
"""A model file that lays passive joint springs over a fetal model (issue 18: a study of joint
stiffness inside the ranges; MODEL.md has none):

  joint_stiffness_variant.py BASE OUT --stiffness K [--damping C] [--scale inertia]

writes OUT, a model file that `extends` BASE (e.g. models/fetus/alive_tpd.toml) and gives every
joint between two segments (not the navel's mount on the uterus) a spring whose rest is the
joint's initial position: pin and universal joints one per coordinate, ball joints one
rotational spring. K in N·m/rad, C in N·m·s/rad, the same at every joint, or with
--scale mass times the child segment's mass over 0.01 kg (about a forearm's)."""
import argparse
import os
import sys
import tomllib


def segments_of(path, seen=None):
    """The [[segment]] entries of a model file after its extends and include chain, merged by
    name (the order of first appearance)."""
    seen = seen or set()
    path = os.path.abspath(path)
    if path in seen:
        sys.exit(f"{path}: extends loop")
    seen.add(path)
    with open(path, "rb") as f:
        doc = tomllib.load(f)
    base = os.path.dirname(path)
    merged = {}
    order = []

    def lay(entries):
        for e in entries:
            if e["name"] not in merged:
                merged[e["name"]] = {}
                order.append(e["name"])
            merged[e["name"]].update(e)

    if "extends" in doc:
        lay(segments_of(os.path.join(base, doc["extends"]), seen))
    for inc in doc.get("include", []):
        lay(segments_of(os.path.join(base, inc), seen))
    lay(doc.get("segment", []))
    return [merged[n] for n in order]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("base")
    ap.add_argument("out")
    ap.add_argument("--stiffness", type=float, required=True)
    ap.add_argument("--damping", type=float, default=0.0)
    ap.add_argument("--include", action="store_true",
                    help="write a file to `include` (no extends line): the springs alone")
    ap.add_argument("--scale", choices=["none", "mass"], default="none",
                    help="mass: K and C times the child segment's mass / 0.01 kg")
    a = ap.parse_args()
    if a.stiffness < 0 or a.damping < 0:
        sys.exit("stiffness and damping must be >= 0")
    segs = segments_of(a.base)
    lines = [f"# Passive joint springs at the initial posture of {os.path.basename(a.base)}'s joints: "
             f"k = {a.stiffness:g} N·m/rad, c = {a.damping:g} N·m·s/rad (scale: {a.scale}).",
             "# Written by `python3 tools/joint_stiffness_variant.py " + " ".join(sys.argv[1:]) + "`."]
    if not a.include:
        lines.append(f'extends = "{os.path.relpath(os.path.abspath(a.base), os.path.dirname(os.path.abspath(a.out)))}"')
    lines.append("")
    n = 0
    for s in segs:
        parent = s.get("parent", "ground")
        joint = s.get("joint")
        if parent == "ground" or joint not in ("pin", "universal", "ball"):
            continue
        f = 1.0
        if a.scale == "mass":
            mass = s.get("solid", {}).get("mass", s.get("mass"))
            if mass is None:
                sys.exit(f"segment {s['name']}: no mass given in the file (needed for --scale mass)")
            f = mass / 0.01
        k, c = a.stiffness * f, a.damping * f
        if joint == "ball":
            spring = f'[{{ stiffness = {k:.6g}, damping = {c:.6g}, rest = "initial" }}]'
        else:
            m = 1 if joint == "pin" else 2
            spring = "[" + ", ".join(f'{{ coordinate = {i}, stiffness = {k:.6g}, damping = {c:.6g}, rest = "initial" }}'
                                     for i in range(m)) + "]"
        lines += ["[[segment]]", f'name = "{s["name"]}"', f"spring = {spring}", ""]
        n += 1
    with open(a.out, "w") as f:
        f.write("\n".join(lines))
    print(f"{a.out}: springs on {n} joints")


if __name__ == "__main__":
    main()
