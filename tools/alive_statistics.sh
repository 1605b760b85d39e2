#!/usr/bin/env bash
# Issue 16 item 4: does the fast setting give the experiment's measures within the seed-to-seed
# spread of a tight reference? On the stand-in alive fetus (../shared/fixtures/rough_alive_fetus:
# seeds differ through the initial weights and oscillator states), `fetalsim study integrators
# --statistics` runs each configuration and the reference for every seed, then
# tools/study_statistics.py compares jerk per site, hand-face contact, wall-contact time and
# each muscle's mean activation against the reference's own seed spread (OUT/statistics.csv).
#
# usage: [SCENARIO=S] [WINDOW=W] [REFERENCE="k=v ..."] bash tools/alive_statistics.sh [OUT] [HORIZON] [SEEDS] ["label: key=value ..."]...
#   defaults: runs/alive_statistics, 0.5 s, 1,2,3, and one configuration "fast" (the scenario's
#   solver with the default history step). The reference: Adams, fixed point, rtol 1e-7,
#   atol 1e-9, every step recorded, and what REFERENCE adds. Contact and jerk windows of W
#   (default 0.1 s). SCENARIO: a scenario file instead of the stand-in (e.g.
#   scenarios/fetus_alive_tpd.toml, the anatomical alive fetus).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT="${1:-runs/alive_statistics}"; H="${2:-0.5}"; SEEDS="${3:-1,2,3}"
shift $(( $# > 3 ? 3 : $# ))
FIXTURE=../shared/fixtures/rough_alive_fetus
W="${WINDOW:-0.1}"
if [ -n "${SCENARIO:-}" ]; then
  SCEN="$SCENARIO"
else
  mkdir -p "$OUT/model"
  python3 "$FIXTURE/gen_rough_alive.py" . "$OUT/model/rough_alive.toml" > /dev/null
  cp "$FIXTURE/scenario.toml" "$OUT/model/"
  SCEN="$OUT/model/scenario.toml"
fi
CONFIGS=()
if [ $# -eq 0 ]; then CONFIGS+=(--config "fast: solver.history_step=1e-4"); fi
for c in "$@"; do CONFIGS+=(--config "$c"); done
build/fetalsim study integrators "$SCEN" --out "$OUT/study" --statistics --seeds "$SEEDS" \
  --horizon "$H" --rtols 1e-6 "${CONFIGS[@]}" \
  --reference "solver.method=adams solver.iteration=fixed_point solver.rtol=1e-7 solver.atol=1e-9 solver.history_step=0 ${REFERENCE:-}" \
  --set output.jerk_windows.window="$W" --set output.contact_windows.window="$W"
