#!/usr/bin/python3
"""Strict comparison of two HDF5 files, for the tests.

h5diff 1.10 exits 0 when two datasets differ in shape (DESIGN.md pitfall 12), so a truncated
results.h5 would pass it. This comparer requires, object by object:

  * the same set of object names (groups, datasets, committed datatypes, soft and external
    links, the links' targets), and the same kind of object under each name;
  * the same attributes on every object, the root group included: names, HDF5 types, shapes
    and values (raw bytes);
  * for datasets: shape, maximum shape, HDF5 type and numpy dtype, layout, chunk shape,
    filter pipeline (filters, flags and parameters, e.g. the deflate level), and the data's
    raw bytes (a NaN equals only a bit-identical NaN; +0.0 and -0.0 differ).

Usage: h5compare.py [--ignore PATH]... [--max-diffs N] [--quiet] A.h5 B.h5
  --ignore PATH   skip the object PATH (and, for a group, everything below it) in both files;
                  repeatable
  --max-diffs N   print at most N differences (default 20; the count is printed after them)
  --quiet         print nothing; the exit code alone tells
Exit code: 0 equal, 1 different, 2 usage error or a file that cannot be read.
"""
import argparse
import sys

import h5py
import numpy as np


class ReadError(Exception):
    pass


def norm(path):
    return "/" + path.strip("/") if path.strip("/") else "/"


def walk(f, ignored):
    """Every object of the file by absolute path: (kind, object or link target)."""
    out = {"/": ("group", f)}

    def rec(group, prefix):
        for name in group.keys():
            path = prefix.rstrip("/") + "/" + name
            if path in ignored:
                continue
            link = group.get(name, getlink=True)
            if isinstance(link, h5py.SoftLink):
                out[path] = ("soft link", link.path)
                continue
            if isinstance(link, h5py.ExternalLink):
                out[path] = ("external link", (link.filename, link.path))
                continue
            obj = group[name]
            if isinstance(obj, h5py.Group):
                out[path] = ("group", obj)
                rec(obj, path)
            elif isinstance(obj, h5py.Dataset):
                out[path] = ("dataset", obj)
            elif isinstance(obj, h5py.Datatype):
                out[path] = ("datatype", obj)
            else:
                out[path] = ("unknown object", None)

    rec(f, "/")
    return out


def element_bytes(arr):
    """The array's raw bytes as an (elements, itemsize) uint8 matrix; structured types field by
    field (so padding bytes, which carry nothing, never count)."""
    arr = np.ascontiguousarray(arr).reshape(-1)
    if arr.dtype.fields:
        parts = [element_bytes(arr[name]) for name in arr.dtype.names]
        return np.concatenate(parts, axis=1) if parts else np.zeros((arr.size, 0), np.uint8)
    if arr.dtype.itemsize == 0:
        return np.zeros((arr.size, 0), np.uint8)
    return arr.view(np.uint8).reshape(arr.size, arr.dtype.itemsize)


def has_objects(dtype):
    if dtype.fields:
        return any(has_objects(dtype.fields[n][0]) for n in dtype.names)
    if dtype.subdtype is not None:
        return has_objects(dtype.subdtype[0])
    return dtype.kind == "O"


def first_difference(x, y, offset=0):
    """None when x and y (same dtype and shape) hold the same bytes, else a description of the
    first element that differs (its index along the first axis counted from `offset`)."""
    x = np.asarray(x)
    y = np.asarray(y)

    def where(i):
        if not x.shape:
            return "()"
        index = [int(k) for k in np.unravel_index(i, x.shape)]
        index[0] += offset
        return "(%s)" % ", ".join(map(str, index))

    if has_objects(x.dtype):  # variable-length strings or sequences: compare the values
        fx, fy = x.reshape(-1), y.reshape(-1)
        for i in range(fx.size):
            a, b = fx[i], fy[i]
            same = (a.tobytes() == b.tobytes() and a.dtype == b.dtype) if isinstance(a, np.ndarray) \
                else (type(a) is type(b) and a == b)
            if not same:
                return "element %s: %r vs %r" % (where(i), a, b)
        return None
    bx, by = element_bytes(x), element_bytes(y)
    if bx.tobytes() == by.tobytes():
        return None
    i = int(np.nonzero((bx != by).any(axis=1))[0][0])
    return "element %s: %r vs %r (bytes %s vs %s)" % (
        where(i), x.reshape(-1)[i], y.reshape(-1)[i], bx[i].tobytes().hex(), by[i].tobytes().hex())


def read_attr(obj, name):
    aid = h5py.h5a.open(obj.id, name.encode())
    value = obj.attrs[name]
    return aid.get_type(), aid.shape, value


def filters(dcpl):
    out = []
    for i in range(dcpl.get_nfilters()):
        code, flags, values, fname = dcpl.get_filter(i)
        out.append((int(code), int(flags), tuple(int(v) for v in values)))
    return out


def blocks(shape, itemsize, limit=64 << 20):
    """Slices along the first axis of at most about `limit` bytes each."""
    if not shape:
        yield ()
        return
    row = itemsize * int(np.prod(shape[1:], dtype=np.int64))
    step = max(1, limit // max(row, 1))
    for start in range(0, shape[0], step):
        yield (slice(start, min(shape[0], start + step)),)
    if shape[0] == 0:
        yield (slice(0, 0),)


def compare(path_a, path_b, ignored, report):
    try:
        fa = h5py.File(path_a, "r")
    except Exception as e:
        raise ReadError("cannot read %s: %s" % (path_a, e))
    try:
        fb = h5py.File(path_b, "r")
    except Exception as e:
        fa.close()
        raise ReadError("cannot read %s: %s" % (path_b, e))
    with fa, fb:
        try:
            oa, ob = walk(fa, ignored), walk(fb, ignored)
        except Exception as e:
            raise ReadError("cannot list the objects: %s" % e)
        for p in sorted(set(oa) - set(ob)):
            report(p, "%s only in %s" % (oa[p][0], path_a))
        for p in sorted(set(ob) - set(oa)):
            report(p, "%s only in %s" % (ob[p][0], path_b))
        for p in sorted(set(oa) & set(ob)):
            (ka, xa), (kb, xb) = oa[p], ob[p]
            if ka != kb:
                report(p, "a %s vs a %s" % (ka, kb))
                continue
            if ka in ("soft link", "external link", "unknown object"):
                if xa != xb:
                    report(p, "%s to %r vs %r" % (ka, xa, xb))
                continue
            try:
                compare_object(p, ka, xa, xb, report)
            except ReadError:
                raise
            except Exception as e:
                raise ReadError("%s: cannot read: %s" % (p, e))
        return len(oa)


def compare_object(p, kind, a, b, report):
    # Attributes.
    na, nb = set(a.attrs.keys()), set(b.attrs.keys())
    for n in sorted(na - nb):
        report(p, "attribute %r only in the first file" % n)
    for n in sorted(nb - na):
        report(p, "attribute %r only in the second file" % n)
    for n in sorted(na & nb):
        ta, sa, va = read_attr(a, n)
        tb, sb, vb = read_attr(b, n)
        if not ta.equal(tb):
            report(p, "attribute %r: type %s vs %s" % (n, np.asarray(va).dtype, np.asarray(vb).dtype))
        elif sa != sb:
            report(p, "attribute %r: shape %s vs %s" % (n, sa, sb))
        else:
            if isinstance(va, h5py.Empty) or isinstance(vb, h5py.Empty):
                d = None if isinstance(va, h5py.Empty) == isinstance(vb, h5py.Empty) else "empty vs not"
            else:
                d = first_difference(va, vb)
            if d:
                report(p, "attribute %r: %s" % (n, d))
    if kind == "datatype":
        if not a.id.equal(b.id):
            report(p, "committed datatype %s vs %s" % (a.dtype, b.dtype))
        return
    if kind != "dataset":
        return
    # Dataset: shape, type, storage, data.
    diffs = []
    if a.shape != b.shape:
        diffs.append("shape %s vs %s" % (a.shape, b.shape))
    if a.maxshape != b.maxshape:
        diffs.append("maximum shape %s vs %s" % (a.maxshape, b.maxshape))
    if a.dtype != b.dtype or not a.id.get_type().equal(b.id.get_type()):
        diffs.append("dtype %s vs %s" % (a.dtype, b.dtype))
    pa, pb = a.id.get_create_plist(), b.id.get_create_plist()
    if pa.get_layout() != pb.get_layout():
        diffs.append("layout %d vs %d" % (pa.get_layout(), pb.get_layout()))
    if a.chunks != b.chunks:
        diffs.append("chunks %s vs %s" % (a.chunks, b.chunks))
    if filters(pa) != filters(pb):
        diffs.append("filters %s vs %s" % (filters(pa), filters(pb)))
    for d in diffs:
        report(p, d)
    if diffs:
        return
    if a.shape is None:  # a null dataspace: no data
        return
    for sel in blocks(a.shape, a.dtype.itemsize):
        d = first_difference(a[sel] if sel else a[()], b[sel] if sel else b[()],
                             sel[0].start if sel else 0)
        if d:
            report(p, "data differ at " + d)
            return


def main(argv):
    ap = argparse.ArgumentParser(description="Strict comparison of two HDF5 files.")
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--ignore", action="append", default=[], metavar="PATH",
                    help="skip this object (a group: its whole subtree); repeatable")
    ap.add_argument("--max-diffs", type=int, default=20, metavar="N")
    ap.add_argument("-q", "--quiet", action="store_true")
    args = ap.parse_args(argv)
    ignored = {norm(p) for p in args.ignore}
    found = []

    def report(path, what):
        found.append((path, what))
        if not args.quiet and len(found) <= args.max_diffs:
            print("%s: %s" % (path, what))

    try:
        n = compare(args.a, args.b, ignored, report)
    except ReadError as e:
        print("h5compare: %s" % e, file=sys.stderr)
        return 2
    if found:
        if not args.quiet:
            more = len(found) - args.max_diffs
            if more > 0:
                print("... and %d more" % more)
            print("h5compare: %s and %s differ (%d difference%s)"
                  % (args.a, args.b, len(found), "" if len(found) == 1 else "s"))
        return 1
    if not args.quiet:
        print("h5compare: %s and %s are equal (%d objects)" % (args.a, args.b, n))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
