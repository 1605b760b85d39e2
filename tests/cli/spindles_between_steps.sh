#!/usr/bin/env bash
# The spindles between steps (muscles.spindles = between_steps) solve the same equations as the
# spindles in CVODE's vector: on the one-joint model (12 muscles, chaotic at I_tonic 1) over
# 0.1 s, at rtol 1e-10 and atol 1e-12 for both (spindle_tol 1e-12), q agrees within 1e-6 rad
# (measured 3.6e-7; a reference at rtol 1e-12 moves A itself by 2.4e-7), and at the scenario's
# own tolerances the between-step run is no less accurate than the solver's (measured 9.9e-7
# and 1.7e-6 rad from the tight solver run; allowed 1.5 times the solver's). Ia and the
# intrafusal lengths agree within 2e-7 m at the tight tolerances (measured 7.2e-8, 5.2e-8).
set -eu
FETALSIM="$1"; SCEN="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
out=(--duration 0.1 --quiet --set output.q.rate=1000 --set output.muscles.rate=1000)
tight=(--set solver.atol_scale=0 --set solver.rtol=1e-10 --set solver.atol=1e-12)
"$FETALSIM" run "$SCEN" --out "$tmp/A" "${out[@]}" "${tight[@]}" > /dev/null
"$FETALSIM" run "$SCEN" --out "$tmp/B" "${out[@]}" "${tight[@]}" --set muscles.spindles=between_steps --set muscles.spindle_tol=1e-12 > /dev/null
"$FETALSIM" run "$SCEN" --out "$tmp/C" "${out[@]}" --set muscles.spindles=between_steps > /dev/null
"$FETALSIM" run "$SCEN" --out "$tmp/D" "${out[@]}" > /dev/null
/usr/bin/python3 - "$tmp" <<'PY'
import sys, h5py, numpy as np
d = sys.argv[1]
f = {k: h5py.File(f"{d}/{k}/results.h5", "r") for k in "ABCD"}
q = {k: f[k]["q/data"][()] for k in "ABCD"}
assert all(q[k].shape == q["A"].shape and q[k].shape[0] == 101 for k in "BCD"), {k: q[k].shape for k in "ABCD"}
err = {k: np.abs(q[k] - q["A"]).max() for k in "BCD"}
assert np.abs(q["A"] - q["A"][0]).max() > 1e-3, "the link does not move"
cols = lambda k: [c.decode() if isinstance(c, bytes) else c for c in f[k]["muscles"].attrs["columns"]]
ca, cb = cols("A"), cols("B")
for suffix in (".intrafusal", ".ia_f3"):
    ia = [i for i, c in enumerate(ca) if c.endswith(suffix)]
    ib = [cb.index(ca[i]) for i in ia]
    e = np.abs(f["A"]["muscles/data"][()][:, ia] - f["B"]["muscles/data"][()][:, ib]).max()
    assert len(ia) == 12 and e < 2e-7, (suffix, e)
assert err["B"] < 1e-6, f"between steps and in the solver differ by {err['B']:.3g} rad at tight tolerances"
assert err["C"] <= 1.5 * err["D"], f"between steps {err['C']:.3g} rad, in the solver {err['D']:.3g} rad"
print("q from the tight solver run: between steps (tight) %.3g, between steps %.3g, solver %.3g rad" % (err["B"], err["C"], err["D"]))
PY
