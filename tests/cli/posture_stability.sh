#!/usr/bin/env bash
# bench/posture_stability's linearisation against the analytic one: the validation pendulum
# (1 kg point mass, 1 m, released at rest from 150 degrees) has θ̈ = −(g/L)·sin θ, so
# ∂θ̈/∂θ = −(g/L)·cos 150° = 8.49571 /s²: one growing mode, e-folding 1/√λ = 343 ms. Central
# differences of 1e-6 rad are exact to about 1e-11 here; allowed 1e-6 relative.
set -eu
BENCH="$1"; SCEN="$2"
out=$("$BENCH" "$SCEN")
echo "$out" | grep -q "1 eigenvalues with a positive real part, 0 neutral" || { echo "FAIL: $out"; exit 1; }
lam=$(echo "$out" | awk '/pendulum.rate/ {print $1}')
/usr/bin/python3 - "$lam" <<'PY'
import math, sys
lam, want = float(sys.argv[1]), -9.81 * math.cos(math.radians(150.0))
assert abs(lam / want - 1) < 1e-6, (lam, want)
print(f"pendulum at 150 degrees: eigenvalue {lam} /s^2, analytic {want:.7g}")
PY
