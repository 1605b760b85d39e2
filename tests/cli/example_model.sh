#!/usr/bin/env bash
# The README's model-file example (models/examples/arm.toml) builds and runs: `info` prints
# what it built, and the run stores the wrist site's position, velocity and acceleration,
# with the position consistent with the velocity (central differences at 4 kHz).
set -eu
FETALSIM="$1"; SRC="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$FETALSIM" info "$SRC/scenarios/example_arm.toml" > "$tmp/info.txt"
for want in "segments, 2 muscles, 2 skins, 29 tactile points, 1 sites" "muscle biceps" "site wrist" "no muscle-to-alpha"; do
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
