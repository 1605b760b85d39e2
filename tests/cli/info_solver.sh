#!/usr/bin/env bash
# `info` reports the solver the run will use (issue 22, item 2): the method and iteration, the
# absolute tolerances as resolved (one value, or solver.atol_scale times each state's typical
# magnitude, with solver.block_atol's blocks), Newton's Jacobian age and columns, and where the
# skin's and the spindles' sensors are integrated; `--set` overrides show.
set -eu
FETALSIM="$1"; SRC="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
expect() {  # expect FILE TEXT...
  local f="$1"; shift
  for want in "$@"; do
    grep -qF -- "$want" "$f" || { echo "FAIL: info lacks '$want'"; grep -A3 '^solver:' "$f"; exit 1; }
  done
}
"$FETALSIM" info "$SRC/scenarios/default.toml" > "$tmp/default.txt"
expect "$tmp/default.txt" \
  "solver: Adams (Newton, mechanics block solve), rtol 1e-06, atol 1e-05 x each state's typical magnitude (solver.atol_scale; solver.atol unused), max step 0.005 s" \
  "Newton's Jacobian: kept for up to 51 steps (solver.jacobian_max_age = 0: CVODE's default), linearised columns" \
  "sensors: muscles.spindles = solver, skin.sensors = between_steps"
"$FETALSIM" info "$SRC/scenarios/default.toml" --set 'solver.block_atol="u=1e-6"' --set solver.jacobian_max_age=7 \
  --set solver.jacobian_columns='"full"' --set 'skin.sensors="solver"' > "$tmp/set.txt"
expect "$tmp/set.txt" 'per block "u=1e-6" (solver.block_atol)' "kept for up to 7 steps (solver.jacobian_max_age)" \
  "full columns" "skin.sensors = solver"
"$FETALSIM" info "$SRC/scenarios/chain.toml" > "$tmp/chain.txt"
expect "$tmp/chain.txt" "solver: Adams (fixed point), rtol 1e-08, atol 1e-10, max step none"
if grep -q "^sensors:\|Newton's Jacobian" "$tmp/chain.txt"; then echo "FAIL: the chain has no sensors and no Newton"; exit 1; fi
echo "info reports the solver, its tolerances, its Jacobian and the sensors"
