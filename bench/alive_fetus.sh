#!/usr/bin/env bash
# The alive fetus's benchmark (prints figures; not a test), on the stand-in neuromuscular
# fetus of ../shared/fixtures/rough_alive_fetus/ (198 rough muscles and the 198-unit circuit on
# the TPD fetus: the size, state count and stiffness of the real table, not anatomy) until the
# anatomical muscle table exists. Prints bench_engine's figures: the RHS split by stage and by
# block, the learning update, the per-step costs outside the RHS (the delay recording with its
# recorded tactile drives, the skin's between-step advance, sampling), the run's steps, RHS
# evaluations and CPU per simulated second, the delay history's size, a checkpoint's size and
# write time, and the peak resident set; then a `fetalsim run` of the same scenario with its
# HDF5 results and checkpoints, timed by /usr/bin/time (wall, CPU, peak resident set).
#
# SCENARIO (environment) runs another scenario instead of the stand-in, e.g. the anatomical
# alive fetus: SCENARIO=scenarios/fetus_alive_tpd.toml bash bench/alive_fetus.sh build 1.0
# (bench_engine's stage table is then at that scenario's initial state, the run's figures over
# DURATION of its own motion).
#
# usage: [SCENARIO=S] bash bench/alive_fetus.sh [BUILD_DIR] [DURATION] [--set key=value]...
#        (defaults: build, 0.1 simulated s; each --set goes to both runs)
set -euo pipefail
cd "$(dirname "$0")/.."
B="${1:-build}"; DUR="${2:-0.1}"
shift $(( $# > 2 ? 2 : $# ))
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
if [ -n "${SCENARIO:-}" ]; then
  [ -f "$SCENARIO" ] || { echo "alive_fetus.sh: scenario $SCENARIO not found" >&2; exit 2; }
  SC="$SCENARIO"; WHAT="$SCENARIO"
else
  FIXTURE=../shared/fixtures/rough_alive_fetus
  [ -f "$FIXTURE/gen_rough_alive.py" ] || { echo "alive_fetus.sh: $FIXTURE not found (shared/ beside the project)" >&2; exit 2; }
  python3 "$FIXTURE/gen_rough_alive.py" . "$W/rough_alive.toml" > /dev/null
  cp "$FIXTURE/scenario.toml" "$W/"
  SC="$W/scenario.toml"; WHAT="the stand-in alive fetus"
fi
SETS=()
RUNSETS=()
while [ $# -gt 0 ]; do
  case "$1" in
    --set) SETS+=(--set "$2"); RUNSETS+=(--set "$2"); shift 2 ;;
    *) echo "alive_fetus.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
echo "==== bench_engine on $WHAT, $DUR simulated s ${SETS[*]:-}"
"$B/bench/bench_engine" "$SC" 20 "$DUR" "${SETS[@]}"
echo "==== fetalsim run (results.h5 and checkpoints), $DUR simulated s"
/usr/bin/time -f "wall %e s, CPU %U s user + %S s system, peak resident set %M kB" \
  "$B/fetalsim" run "$SC" --duration "$DUR" --out "$W/run" --quiet "${RUNSETS[@]}" 2>&1 |
  grep -E "^solver|^speed|^wall"
ls -l "$W/run/checkpoints" | awk 'NR > 1 { printf "checkpoint %s: %.1f MB\n", $9, $5 / 1e6 }'
