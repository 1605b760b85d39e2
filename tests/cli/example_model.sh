#!/usr/bin/env bash
# The README's model-file example (models/examples/arm.toml) builds and runs: `info` prints
# what it built, and the run stores the wrist site's position, velocity and acceleration,
# with the position consistent with the velocity (central differences at 4 kHz). The MJCF
# example (models/examples/chain.xml) runs too and gives its end point as an output group.
set -eu
FETALSIM="$1"; SRC="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$FETALSIM" info "$SRC/scenarios/example_arm.toml" > "$tmp/info.txt"
for want in "segments, 2 muscles, 2 skins (1536 physics faces, 1536 fluid faces), 29 tactile points, 1 sites" "muscle biceps" "site wrist" "no muscle-to-alpha"; do
  grep -q "$want" "$tmp/info.txt" || { echo "FAIL: info lacks '$want'"; cat "$tmp/info.txt"; exit 1; }
done
"$FETALSIM" run "$SRC/scenarios/example_arm.toml" --out "$tmp/r" --duration 0.5 --quiet --set output.sites.rate=4000 > /dev/null
/usr/bin/python3 - "$tmp/r/results.h5" <<'PY'
import sys, h5py, numpy as np
with h5py.File(sys.argv[1], "r") as f:
    cols = [c.decode() if isinstance(c, bytes) else c for c in f["sites"].attrs["columns"]]
    assert cols[:3] == ["wrist.px", "wrist.py", "wrist.pz"] and len(cols) == 9, cols
    t, d = f["sites/time"][:], f["sites/data"][:]
    labels = [c.decode() if isinstance(c, bytes) else c for c in f["model/tactile_points"].attrs["labels"]]
    assert labels == ["upper_arm", "forearm"], labels
assert len(t) == 2001, len(t)
v_fd = (d[2:, 0:3] - d[:-2, 0:3]) / (t[2:] - t[:-2])[:, None]
err, scale = np.abs(v_fd - d[1:-1, 3:6]).max(), np.abs(d[:, 3:6]).max()
assert scale > 0 and err < 1e-2 * scale, (err, scale)
print(f"example model: wrist speed up to {scale:.3g} m/s, finite-difference check {err / scale:.1e}")
PY
"$FETALSIM" run "$SRC/scenarios/example_mjcf_chain.toml" --out "$tmp/m" --duration 0.5 --quiet > /dev/null
/usr/bin/python3 - "$tmp/m/results.h5" <<'PY'
import sys, h5py, numpy as np
with h5py.File(sys.argv[1], "r") as f:
    cols = [c.decode() if isinstance(c, bytes) else c for c in f["sites"].attrs["columns"]]
    d = f["sites/data"][:]
assert cols[0] == "end.px" and d.shape == (101, 9), (cols[:3], d.shape)
# The end point of five 0.1 m segments hanging from the origin stays within 0.5 m of it.
r = np.linalg.norm(d[:, 0:3], axis=1)
assert 0.1 < r.min() and r.max() <= 0.5 + 1e-12, (r.min(), r.max())
print(f"MJCF example: end point {r.min():.3f}-{r.max():.3f} m from the pivot")
PY
