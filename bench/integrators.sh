#!/usr/bin/env bash
# Integrator comparison (prints figures; not a test): each solver.method on
# scenarios/pendulum.toml, chain.toml and simple_uneven.toml for a short run, with each
# scenario's own tolerances (semi_implicit_euler at solver.fixed_step, default 1e-4 s): steps
# and RHS evaluations per simulated second and the wall time, as `fetalsim run` reports them.
#
# usage: bash bench/integrators.sh [BUILD_DIR] [METHODS...]
#   (defaults: build; adams bdf rk_merson cpodes_bdf cpodes_adams semi_implicit_euler)
set -uo pipefail
cd "$(dirname "$0")/.."
B="${1:-build}"; shift || true
METHODS=("$@")
[ ${#METHODS[@]} -eq 0 ] && METHODS=(adams bdf rk_merson cpodes_bdf cpodes_adams semi_implicit_euler)
OUT="$(mktemp -d)"
trap 'rm -rf "$OUT"' EXIT
printf "%-18s %-20s %8s %12s %12s %10s\n" scenario method sim_s "steps/sim_s" "rhs/sim_s" wall_s
for sc in pendulum:2 chain:1 simple_uneven:0.5; do
  name="${sc%%:*}"; dur="${sc##*:}"
  for m in "${METHODS[@]}"; do
    log="$OUT/$name-$m.log"
    if "$B/fetalsim" run "scenarios/$name.toml" --out "$OUT/$name-$m" --duration "$dur" \
        --set "solver.method=$m" --quiet >"$log" 2>&1; then
      # speed: X simulated s per wall s (W s wall for D s simulated), S steps and R RHS evaluations per simulated s
      awk -v n="$name" -v m="$m" -v d="$dur" '/^speed:/ {
          for (i = 1; i <= NF; ++i) { if ($i == "wall" && $(i+1) == "for") w = $(i-2); if ($i == "steps") s = $(i-1); if ($i == "RHS") r = $(i-1) }
          gsub(/\(/, "", w); printf "%-18s %-20s %8s %12s %12s %10s\n", n, m, d, s, r, w }' "$log"
    else
      printf "%-18s %-20s %8s failed: %s\n" "$name" "$m" "$dur" "$(grep -m1 -i 'error\|fail' "$log")"
    fi
  done
done
