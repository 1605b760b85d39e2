#!/usr/bin/python3
"""Self-test of h5compare.py: it must find each kind of difference that a broken results.h5
could show (h5diff 1.10 passes some of them), pass two files written twice by the same code,
and tell a read error (exit 2) from a difference (exit 1).

Usage: test_h5compare.py [path/to/h5compare.py]   (default: beside this script)
"""
import contextlib
import importlib.util
import io
import os
import subprocess
import sys
import tempfile

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
COMPARER = sys.argv[1] if len(sys.argv) > 1 else os.path.join(HERE, "h5compare.py")


def write(path, change=None):
    """A small file shaped like results.h5: extendable chunked time series, a matrix series,
    attributes of several types, a string dataset, a scalar and a link. `change(f)` alters it
    after it is written."""
    rng = np.random.default_rng(7)
    with h5py.File(path, "w") as f:
        f.attrs["fetalsim_version"] = "0.1.0"
        f.attrs["seed"] = np.int64(1)
        q = f.create_group("q")
        q.attrs["units"] = "rad"
        t = np.arange(201) * 0.01
        q.create_dataset("time", data=t, maxshape=(None,), chunks=(64,))
        q.create_dataset("values", data=rng.standard_normal((201, 3)), maxshape=(None, 3),
                         chunks=(64, 3), compression="gzip", compression_opts=4)
        g = f.create_group("circuit_params")
        g.create_dataset("W_no", data=rng.standard_normal((21, 4, 5)).astype(np.float32),
                         chunks=(1, 4, 5))
        g.attrs["gains"] = np.array([0.5, 1.0, np.nan])
        s = f.create_group("solver")
        s.create_dataset("stats", data=np.array([10, 20, 30], dtype=np.int64))
        s.create_dataset("method", data="BDF", dtype=h5py.string_dtype())
        s.create_dataset("rtol", data=1e-6)
        s.create_dataset("nan_row", data=np.array([0.0, np.nan, 1.0]))
        f["q_link"] = h5py.SoftLink("/q")
        f.create_group("empty")
        if change:
            change(f)


def truncate(f):  # one row fewer: what a crash before the last flush would leave
    for name in ("q/time", "q/values"):
        d = f[name]
        d.resize(d.shape[0] - 1, axis=0)


def retype(f):  # the same values as float32
    v = f["q/time"][()]
    del f["q/time"]
    f["q"].create_dataset("time", data=v.astype(np.float32), maxshape=(None,), chunks=(64,))


def flip_byte(f):  # one bit of one element of one matrix
    d = f["circuit_params/W_no"]
    a = d[()]
    a.view(np.uint8).reshape(-1)[1234] ^= 0x01
    d[...] = a


def drop_dataset(f):
    del f["solver/stats"]


def extra_attribute(f):
    f["q/values"].attrs["note"] = "extra"


def attribute_value(f):
    f["q"].attrs["units"] = "deg"


def root_attribute(f):
    f.attrs["seed"] = np.int64(2)


def rechunk(f):
    v = f["q/time"][()]
    del f["q/time"]
    f["q"].create_dataset("time", data=v, maxshape=(None,), chunks=(32,))


def no_compression(f):
    v = f["q/values"][()]
    del f["q/values"]
    f["q"].create_dataset("values", data=v, maxshape=(None, 3), chunks=(64, 3))


def other_nan(f):  # a NaN with another payload: not bit-identical
    a = f["solver/nan_row"][()]
    a.view(np.uint64)[1] = np.uint64(0x7FF8000000000001)
    f["solver/nan_row"][...] = a


def negative_zero(f):
    a = f["solver/nan_row"][()]
    a[0] = -0.0
    f["solver/nan_row"][...] = a


def string_value(f):
    del f["solver/method"]
    f["solver"].create_dataset("method", data="ADM", dtype=h5py.string_dtype())


def extra_group(f):
    f.create_group("empty/more")


def link_target(f):
    del f["q_link"]
    f["q_link"] = h5py.SoftLink("/solver")


def last_row(f):  # the last element of a series (an index counted across blocks)
    d = f["q/time"]
    d[-1] = d[-1] + 1e-12


spec = importlib.util.spec_from_file_location("h5compare", COMPARER)
h5compare = importlib.util.module_from_spec(spec)
spec.loader.exec_module(h5compare)


def run(*args):
    """The comparer's exit code and output, in this process (a new interpreter for each case
    would cost more than the comparisons); main() returns what the script exits with."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
        try:
            rc = h5compare.main(list(args))
        except SystemExit as e:  # argparse's usage errors
            rc = e.code
    return rc, out.getvalue()


def run_script(*args):
    p = subprocess.run(["/usr/bin/python3", COMPARER, *args], capture_output=True, text=True)
    return p.returncode, p.stdout + p.stderr


failures = []
passes = []


def expect(what, code, args, names=()):
    rc, out = run(*args)
    ok = rc == code and all(n in out for n in names) and not ("--quiet" in args and out)
    print("%s %s: exit %d%s" % ("ok  " if ok else "FAIL", what, rc,
                                  "" if ok else " (expected %d, naming %s)\n%s" % (code, names, out)))
    (passes if ok else failures).append(what)


with tempfile.TemporaryDirectory() as tmp:
    base = os.path.join(tmp, "base.h5")
    write(base)
    twice = os.path.join(tmp, "twice.h5")
    write(twice)
    expect("identical files (written twice by the same code)", 0, [base, twice])
    expect("a file against itself", 0, [base, base])
    cases = [
        ("one row fewer (truncated)", truncate, ["/q/time", "shape (201,) vs (200,)"]),
        ("a different dtype", retype, ["/q/time", "dtype"]),
        ("a changed byte", flip_byte, ["/circuit_params/W_no", "data differ"]),
        ("a missing dataset", drop_dataset, ["/solver/stats", "only in"]),
        ("an extra attribute", extra_attribute, ["/q/values", "'note'"]),
        ("an attribute's value", attribute_value, ["/q", "'units'"]),
        ("a root attribute's value", root_attribute, ["/:", "'seed'"]),
        ("a different chunk shape", rechunk, ["/q/time", "chunks (64,) vs (32,)"]),
        ("a different filter pipeline", no_compression, ["/q/values", "filters"]),
        ("a NaN of another bit pattern", other_nan, ["/solver/nan_row", "element (1)"]),
        ("-0.0 against +0.0", negative_zero, ["/solver/nan_row", "element (0)"]),
        ("a variable-length string", string_value, ["/solver/method"]),
        ("an extra group", extra_group, ["/empty/more", "group only in"]),
        ("a soft link's target", link_target, ["/q_link", "soft link"]),
        ("the last element of a series", last_row, ["/q/time", "element (200)"]),
    ]
    for what, change, names in cases:
        other = os.path.join(tmp, change.__name__ + ".h5")
        write(other, change)
        expect(what, 1, [base, other], names)
        expect(what + ", files swapped", 1, [other, base])
        expect(what + ", --quiet prints nothing", 1, ["--quiet", base, other])
    # --ignore skips exactly the object named (and a group's subtree), nothing else.
    expect("--ignore of the differing dataset", 0,
           ["--ignore", "/circuit_params/W_no", base, os.path.join(tmp, "flip_byte.h5")])
    expect("--ignore without the leading slash", 0,
           ["--ignore", "solver/stats", base, os.path.join(tmp, "drop_dataset.h5")])
    expect("--ignore of a group skips its subtree", 0,
           ["--ignore", "/q", base, os.path.join(tmp, "truncate.h5")])
    expect("--ignore of another object does not hide a difference", 1,
           ["--ignore", "/q/values", base, os.path.join(tmp, "truncate.h5")], ["/q/time"])
    expect("--ignore, repeated", 0,
           ["--ignore", "/q/time", "--ignore", "/q/values", base, os.path.join(tmp, "truncate.h5")])
    # Read and usage errors: exit 2, never 0 or 1.
    expect("a missing file", 2, [base, os.path.join(tmp, "nonexistent.h5")], ["nonexistent.h5"])
    garbage = os.path.join(tmp, "garbage.h5")
    with open(garbage, "wb") as g:
        g.write(b"not an HDF5 file\n" * 10)
    expect("a file that is not HDF5", 2, [garbage, base], ["garbage.h5"])
    cut = os.path.join(tmp, "cut.h5")
    with open(base, "rb") as src, open(cut, "wb") as dst:
        dst.write(src.read()[: os.path.getsize(base) // 2])
    code, _ = run(base, cut)
    ok = code in (1, 2)  # half a file: unreadable (2) or, if its superblock survives, different
    print("%s a file cut in half: exit %d" % ("ok  " if ok else "FAIL", code))
    (passes if ok else failures).append("a file cut in half")
    expect("one file only (usage)", 2, [base])
    expect("an unknown option (usage)", 2, ["--nope", base, twice])
    # The script itself, as the command-line tests run it: its exit codes.
    for what, code, args in (("script, equal files", 0, [base, twice]),
                             ("script, a truncated file", 1, [base, os.path.join(tmp, "truncate.h5")]),
                             ("script, a missing file", 2, [base, os.path.join(tmp, "nonexistent.h5")])):
        rc, out = run_script(*args)
        print("%s %s: exit %d" % ("ok  " if rc == code else "FAIL", what, rc))
        if rc != code:
            print(out)
        (passes if rc == code else failures).append(what)

print("h5compare: %d passed, %d failed" % (len(passes), len(failures)))
sys.exit(1 if failures else 0)
