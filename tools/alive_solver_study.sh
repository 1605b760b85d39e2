#!/usr/bin/env bash
# Issue 16, item 1: which corrector for the alive fetus (docs/integrators.md, "The alive fetus's
# solver")? For three regimes, `bench/step_diagnosis` over the first DURATION simulated
# seconds of each configuration prints one table row: steps, RHS evaluations (the Jacobians'
# difference quotients included), convergence failures, Jacobians and thread CPU seconds.
#   rest:     scenarios/fetus_alive_tpd.toml as it is (I_tonic 0.6, joints at 1e-3 N·m/rad);
#   held:     I_tonic 1.2, muscle -> alpha on, joints at 0.1 N·m/rad (the start holds, the
#             oscillators swing);
#   moving:   I_tonic 1.2, muscle -> alpha on, joints at 1e-2 N·m/rad (the body moves).
# With STATISTICS=1 it then runs tools/alive_statistics.sh on "moving" (2 s, seeds 1-3, 0.5 s
# windows): fixed point and Newton-block against the tight fixed-point reference.
# usage: [STATISTICS=1] bash tools/alive_solver_study.sh OUT [DURATION=1.0]
set -euo pipefail
OUT="$1"; T="${2:-1.0}"
SRC="$(cd "$(dirname "$0")/.." && pwd)"
DIAG="${DIAG:-$SRC/build/bench/step_diagnosis}"
mkdir -p "$OUT"
BASE="$SRC/models/fetus/alive_tpd_free_joints.toml"
for k in 1e-1 1e-2; do
  python3 "$SRC/tools/joint_stiffness_variant.py" "$BASE" "$OUT/joints_k$k.toml" --stiffness "$k" > /dev/null
done
for r in held:1e-1 moving:1e-2; do
  cat > "$OUT/${r%%:*}.toml" <<EOF
# tools/alive_solver_study.sh: the alive fetus at I_tonic 1.2 with joints at ${r##*:} N·m/rad.
extends = "$SRC/scenarios/fetus_alive_tpd.toml"
[model]
file = "$OUT/joints_k${r##*:}.toml"
[neuro]
i_tonic = 1.2
muscle_to_alpha = "on"
EOF
done
CONFIGS=("Adams, fixed point:adams fixed_point dense" "Adams, Newton, block:adams newton block"
         "Adams, Newton, structured:adams newton structured" "BDF, Newton, block:bdf newton block")
echo "| regime | configuration | steps | RHS evaluations | convergence failures | Jacobians | CPU s |"
echo "|---|---|---|---|---|---|---|"
for regime in rest held moving; do
  scen="$OUT/$regime.toml"
  [ "$regime" = rest ] && scen="$SRC/scenarios/fetus_alive_tpd.toml"
  for c in "${CONFIGS[@]}"; do
    read -r method iter ls <<< "${c#*:}"
    log="$OUT/diag_${regime}_${method}_${iter}_${ls}.txt"
    "$DIAG" "$scen" "$T" --set solver.method="$method" --set solver.iteration="$iter" \
      --set solver.linear_solver="$ls" > "$log" 2>&1 || { echo "step_diagnosis failed: $log" >&2; exit 1; }
    # solver: N steps, M RHS evaluations (...), error test failures E, iterations I,
    # convergence failures C, linear iterations L, Jacobian evaluations J, restarts R; S CPU s (...)
    grep '^solver:' "$log" | sed 's/[(),;]/ /g' | awk -v reg="$regime" -v cfg="${c%%:*}" '{
      for (i = 1; i <= NF; i++) {
        if ($(i+1) == "steps") st = $i; if ($(i+1) == "RHS" && rhs == "") rhs = $i
        if ($i == "convergence" && $(i+1) == "failures") cf = $(i+2)
        if ($i == "Jacobian" && $(i+1) == "evaluations") jac = $(i+2)
        if ($(i+1) == "CPU" && cpu == "") cpu = $i }
      printf "| %s | %s | %s | %s | %s | %s | %s |\n", reg, cfg, st, rhs, cf, jac, cpu }'
  done
done
if [ "${STATISTICS:-0}" = 1 ]; then
  SCENARIO="$OUT/moving.toml" WINDOW=0.5 bash "$SRC/tools/alive_statistics.sh" "$OUT/statistics" 2 1,2,3 \
    "fixed: solver.iteration=fixed_point solver.history_step=1e-4" \
    "newton_block: solver.iteration=newton solver.linear_solver=block"
fi
