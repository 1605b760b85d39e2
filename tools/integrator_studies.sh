#!/usr/bin/env bash
# The integrator studies of docs/integrators.md, into OUT (default docs/results/integrators):
# work-precision studies of the passive chain, the one-joint model and the passive fetus, and the
# one-joint model's long-run statistics (3 seeds × 300 s per configuration: the longest part,
# about 20 minutes of one core). Each writes study.csv / study.json / work_precision.png (or
# statistics.csv / statistics.png) and tools/study_table.py prints the tables the document gives.
# usage: tools/integrator_studies.sh [OUT] [PART ...]   (parts: chain one_joint fetus statistics; default all)
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
OUT="${1:-$ROOT/docs/results/integrators}"; shift || true
PARTS="${*:-chain one_joint fetus statistics}"
BIN="${FETALSIM_BIN:-$ROOT/build/fetalsim}"
cd "$ROOT"
for part in $PARTS; do
  case "$part" in
    chain)
      "$BIN" study integrators scenarios/chain.toml --out "$OUT/chain" --horizon 2 --repeats 3 \
        --rtols 1e-3,1e-4,1e-5,1e-6,1e-7,1e-8,1e-9 --steps 1e-3,5e-4,2e-4,1e-4,5e-5 ;;
    one_joint)
      "$BIN" study integrators scenarios/simple_uneven.toml --out "$OUT/one_joint" --horizon 0.5 \
        --rtols 1e-4,1e-5,1e-6,1e-7,1e-8 --steps 1e-3,5e-4,2e-4,1e-4 \
        --methods adams_fixed_point,adams_newton_spgmr,adams_newton_block,bdf_newton_spgmr,bdf_newton_block,rk_merson,cpodes_adams,semi_implicit_euler \
        --set skin.sensors=between_steps --set solver.atol_scale=0 \
        --config "adams_newton_block_atolscale1e-5: solver.method=adams solver.iteration=newton solver.linear_solver=block solver.atol_scale=1e-5" \
        --config "adams_newton_block_atolscale1e-7: solver.method=adams solver.iteration=newton solver.linear_solver=block solver.atol_scale=1e-7" ;;
    fetus)
      "$BIN" study integrators scenarios/fetus_tpd.toml --out "$OUT/fetus" --horizon 1.5 \
        --rtols 1e-3,1e-4,1e-5,1e-6,1e-7 --steps 2e-4,1e-4 \
        --methods adams_fixed_point,adams_newton_spgmr,adams_newton_block,rk_merson,semi_implicit_euler \
        --reference "solver.method=adams solver.iteration=fixed_point solver.rtol=1e-10 solver.atol=1e-12" \
        --config "adams_fixed_point_atolscale1e-5: solver.method=adams solver.iteration=fixed_point solver.atol_scale=1e-5" ;;
    statistics)
      # The former one-joint setting (SPGMR, one atol 1e-8, sensors in the solver) as the
      # reference, against the new defaults and against the same without the block solver.
      "$BIN" study integrators scenarios/simple_uneven.toml --out "$OUT/one_joint_statistics" --statistics \
        --seeds 1,2,3 --horizon 300 \
        --reference "solver.rtol=1e-6 solver.atol=1e-8 solver.atol_scale=0 solver.linear_solver=spgmr skin.sensors=solver" \
        --config "block_atol1e-5_between: solver.rtol=1e-6 solver.linear_solver=block solver.atol_scale=1e-5 skin.sensors=between_steps" \
        --config "spgmr_atol1e-5_between: solver.rtol=1e-6 solver.linear_solver=spgmr solver.atol_scale=1e-5 skin.sensors=between_steps"
      /usr/bin/python3 tools/study_runs_solver.py "$OUT/one_joint_statistics"
      rm -rf "$OUT/one_joint_statistics/runs" ;;  # the run folders (100 MB): runs.csv and runs_solver.csv list them
    *) echo "integrator_studies.sh: unknown part '$part' (parts: chain one_joint fetus statistics)" >&2; exit 2 ;;
  esac
done
for s in chain one_joint fetus; do
  [ -f "$OUT/$s/study.csv" ] && { echo "== $s"; /usr/bin/python3 tools/study_table.py "$OUT/$s"; }
done
exit 0
