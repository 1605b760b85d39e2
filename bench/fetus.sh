#!/usr/bin/env bash
# Fetal benchmark (prints figures; not a test): for scenarios/fetus_tpd.toml and
# fetus_uniform.toml, the speed of a run (simulated s per wall s, steps and RHS evaluations per
# simulated s, cost of one accepted step), the RHS cost split by stage (mechanics: Simbody's
# positions, velocities, forces, accelerations; per block sense = the skin's pressure field
# with self-contact and tactile samples) from bench_engine, and the skin's sense split into
# the wall and fluid pressure field, the self-contact broad phase and depths from
# bench_self_contact. The Merkel cells and interneurons run between steps in these scenarios
# (skin.sensors = between_steps): their cost is in the accepted step's, not the RHS's; the
# bench_engine lines under "per accepted step, outside the RHS" give it (the between-step
# advance), with the delay recording and the sampling. Last, one covariance-learning update at
# the fetal sizes (bench_learning; the passive fetus does not learn yet).
#
# usage: bash bench/fetus.sh [BUILD_DIR] [DURATION]   (defaults: build, 2 simulated s)
set -euo pipefail
cd "$(dirname "$0")/.."
B="${1:-build}"; DUR="${2:-2}"
for l in tpd uniform; do
  echo "==== scenarios/fetus_$l.toml"
  "$B/bench/bench_engine" "scenarios/fetus_$l.toml" 200 "$DUR"
  "$B/bench/bench_self_contact" "scenarios/fetus_$l.toml" 200 | grep -v "^  pair\|^pair" | head -40
done
echo "==== covariance learning"
"$B/bench/bench_learning" 200
