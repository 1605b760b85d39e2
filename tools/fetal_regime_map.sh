#!/usr/bin/env bash
# Regime map of the alive fetus (issue 18, item 5; docs/results/fetal_regime_map.md): runs
# I_tonic ∈ ITONICS × both readings of the muscle → α paths (MODEL.md §1.3: on = KS06's Ia → α
# and Ib → α, off = M10 §III-D's none) × M12's three gain pairs (G_α, G_NO) = (0.02, 0.01),
# (0.04, 0.02), (0.06, 0.03) × SEEDS, DURATION simulated seconds each, learning on, the rest as
# scenarios/fetus_alive_tpd.toml (the start at rest), JOBS at a time, into
# OUT/it<I>_m2a<on|off>_g<G_α>_s<seed>/. Started again, it skips finished runs and resumes
# interrupted ones from their newest checkpoint (every 1 s). Then
#   /usr/bin/python3 tools/fetal_regime_map.py OUT
# computes the measures and draws the map.
# M2AS and GAINS (G_α:G_NO pairs) restrict the readings and gain pairs run, so that the cells a
# rule needs can be run first.
# MODEL_FILE (environment) runs the map on another model file (`--set model.file=...`), e.g. a
# variant of tools/joint_stiffness_variant.py (docs/results/joint_stiffness.md).
# EXTRA_SETS (environment): more key=value overrides for every run, e.g. the tolerance the maps
# of docs/results/ were made at before the scenario's became rtol 1e-4:
# EXTRA_SETS="solver.rtol=1e-6 solver.atol=1e-8".
# usage: [MODEL_FILE=M] [EXTRA_SETS="k=v ..."] tools/fetal_regime_map.sh OUT [DURATION=6] [JOBS=1] [SEEDS="1 2"]
#          [ITONICS="0.6 0.8 1.0 1.2"] [M2AS="on off"] [GAINS="0.02:0.01 0.04:0.02 0.06:0.03"]
set -euo pipefail
OUT="$1"; DURATION="${2:-6}"; JOBS="${3:-1}"; SEEDS="${4:-1 2}"; ITONICS="${5:-0.6 0.8 1.0 1.2}"
M2AS="${6:-on off}"; GAINS="${7:-0.02:0.01 0.04:0.02 0.06:0.03}"
SRC="$(cd "$(dirname "$0")/.." && pwd)"
BIN="${FETALSIM_BIN:-$SRC/build/fetalsim}"
SCEN="$SRC/scenarios/fetus_alive_tpd.toml"
mkdir -p "$OUT"
jobs_list() {
  for seed in $SEEDS; do
    for it in $ITONICS; do
      for m2a in $M2AS; do
        for g in $GAINS; do
          echo "$it $m2a ${g%%:*} ${g#*:} $seed"
        done
      done
    done
  done
}
run_one() {
  local it="$1" m2a="$2" ga="$3" gno="$4" seed="$5"
  local dir="$OUT/it${it}_m2a${m2a}_g${ga}_s${seed}"
  if [ -f "$dir/status.toml" ] && grep -q '"complete"' "$dir/status.toml"; then return 0; fi
  # A folder whose writer still runs is left to it; a failed resume (a kill, a full disk) keeps
  # the folder and its checkpoints for the next pass: only a run without any checkpoint starts
  # afresh.
  if [ -f "$dir/lock" ] && kill -0 "$(cat "$dir/lock" 2>/dev/null)" 2>/dev/null; then
    echo "run $dir is being written by pid $(cat "$dir/lock"): skipped" >&2; return 0
  fi
  if [ -d "$dir/checkpoints" ] && [ -n "$(ls -A "$dir/checkpoints" 2>/dev/null)" ]; then
    "$BIN" resume "$dir" --quiet >> "$dir.log" 2>&1 && return 0
    echo "resume of $dir failed (kept; see $dir.log)" >&2; return 0
  fi
  rm -rf "$dir"
  local extra=()
  for kv in $EXTRA_SETS; do extra+=(--set "$kv"); done
  "$BIN" run "$SCEN" --out "$dir" --duration "$DURATION" --seed "$seed" --quiet \
    --set neuro.i_tonic="$it" --set neuro.muscle_to_alpha="$m2a" --set neuro.g_alpha="$ga" --set neuro.g_no="$gno" \
    --set output.checkpoint_interval=1.0 --set output.circuit.rate=20.0 --set output.muscles.rate=20.0 \
    --set output.q.rate=100.0 ${MODEL_FILE:+--set model.file="$MODEL_FILE"} ${extra[@]+"${extra[@]}"} > "$dir.log" 2>&1 ||
    echo "run $dir failed: see $dir.log" >&2
}
MODEL_FILE="${MODEL_FILE:-}"
EXTRA_SETS="${EXTRA_SETS:-}"
export -f run_one; export OUT DURATION SCEN BIN MODEL_FILE EXTRA_SETS
jobs_list | xargs -P "$JOBS" -L 1 bash -c 'run_one $0 $1 $2 $3 $4'
echo "fetal regime map runs done in $OUT"
