#!/usr/bin/env bash
# Integrator comparison (prints figures; not a test): each solver.method on
# scenarios/pendulum.toml, chain.toml and simple_uneven.toml for a short run, with each
# scenario's own tolerances (semi_implicit_euler at solver.fixed_step, default 1e-4 s): steps
# and RHS evaluations per simulated second and the wall time, as `fetalsim run` reports them,
# and the largest difference of the sampled q (100 Hz) from a reference run (CVODE BDF at
# rtol 1e-11, atol 1e-13).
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
# The sampled q of a run, one value per line.
qvalues() { h5dump -d /q/data -y -w 0 -m %.17g "$1/results.h5" | sed -n '/DATA {/,/}/p' | tr ', ' '\n\n' |
            grep -E '^-?[0-9.]+(e[-+]?[0-9]+)?$'; }
printf "%-18s %-20s %8s %12s %12s %10s %12s\n" scenario method sim_s "steps/sim_s" "rhs/sim_s" wall_s "max|q-qref|"
for sc in pendulum:2 chain:1 simple_uneven:0.5; do
  name="${sc%%:*}"; dur="${sc##*:}"
  "$B/fetalsim" run "scenarios/$name.toml" --out "$OUT/$name-ref" --duration "$dur" --set solver.method=bdf \
    --set solver.rtol=1e-11 --set solver.atol=1e-13 --quiet >/dev/null 2>&1 || echo "$name: reference run failed"
  qvalues "$OUT/$name-ref" >"$OUT/$name-ref.q"
  for m in "${METHODS[@]}"; do
    log="$OUT/$name-$m.log"
    if "$B/fetalsim" run "scenarios/$name.toml" --out "$OUT/$name-$m" --duration "$dur" \
        --set "solver.method=$m" --quiet >"$log" 2>&1; then
      # speed: X simulated s per wall s (W s wall for D s simulated), S steps and R RHS evaluations per simulated s
      err=$(qvalues "$OUT/$name-$m" | paste - "$OUT/$name-ref.q" |
            awk '{ d = $1 - $2; if (d < 0) d = -d; if (d > e) e = d } END { printf "%.2e", e }')
      awk -v n="$name" -v m="$m" -v d="$dur" -v e="$err" '/^speed:/ {
          for (i = 1; i <= NF; ++i) { if ($i == "wall" && $(i+1) == "for") w = $(i-2); if ($i == "steps") s = $(i-1); if ($i == "RHS") r = $(i-1) }
          gsub(/\(/, "", w); printf "%-18s %-20s %8s %12s %12s %10s %12s\n", n, m, d, s, r, w, e }' "$log"
    else
      printf "%-18s %-20s %8s failed: %s\n" "$name" "$m" "$dur" "$(grep -m1 -i 'error\|fail' "$log")"
    fi
  done
done
