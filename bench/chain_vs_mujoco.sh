#!/usr/bin/env bash
# The passive 5-segment chain (models/examples/chain.xml, scenarios/example_mjcf_chain.toml)
# with fetalsim and with MuJoCo's RK4, side by side (prints figures; not a test; builds
# nothing: build bench_chain_speed and bench_mujoco_chain first).
#
#  1. Reference: fetalsim (Adams) at rtol 1e-12 and 5e-13; the end site at the horizon from the
#     tighter one, the difference of the two as its uncertainty.
#  2. Equivalence: MuJoCo RK4 at dt 1e-5 and 5e-6 (and their order-2 Richardson extrapolation)
#     against the reference: the two engines integrate the same ODE if these differences are
#     far below the error levels compared (1e-7 m).
#  3. Work-precision grid: MuJoCo RK4 at dt from 1e-2 down to 1e-5 s; fetalsim at rtol 1e-3 ..
#     1e-10 (atol = rtol * ATOL_RATIO) for Adams with fixed-point iteration, Adams with Newton,
#     BDF; plus the configurations given as arguments.
#  4. bench/chain_vs_mujoco.py: end-point error |p(T) - p_ref(T)| in m, wall time and the
#     thread's CPU time (each the min over repeats) into OUT_DIR/chain_vs_mujoco.csv, the
#     work-precision figure OUT_DIR/chain_vs_mujoco.png, and per error level 1e-4 .. 1e-7 m
#     the time each method needs (log-log interpolation along its curve) and the ratio
#     fetalsim / MuJoCo, printed and written to OUT_DIR/chain_vs_mujoco_levels.txt.
#
# usage: bash bench/chain_vs_mujoco.sh OUT_DIR ["label: key=value key=value ..."]...
#   An extra configuration runs over the rtol grid (solver.rtol and solver.atol set first, its
#   own keys after, so it may override them), unless one of its values is a comma-separated
#   list: then that key is its grid, e.g.
#     "sie: solver.method=semi_implicit_euler solver.fixed_step=1e-3,5e-4,2e-4,1e-4"
# environment: BUILD (build), HORIZON (2, s), REPEATS (5), ATOL_RATIO (0.01), EQUIV_DT (the
#   equivalence's two MuJoCo steps, the second half the first: 1e-5,5e-6)
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -lt 1 ]; then
  echo "usage: bash bench/chain_vs_mujoco.sh OUT_DIR [\"label: key=value ...\"]..." >&2
  exit 2
fi
OUT="$1"; shift
B="${BUILD:-build}"; T="${HORIZON:-2}"; R="${REPEATS:-5}"; AR="${ATOL_RATIO:-0.01}"; EQ="${EQUIV_DT:-1e-5,5e-6}"
FS="$B/bench/bench_chain_speed"; MJ="$B/bench/bench_mujoco_chain"
for x in "$FS" "$MJ"; do
  if [ ! -x "$x" ]; then
    echo "chain_vs_mujoco.sh: $x not built (cmake --build $B --target bench_chain_speed bench_mujoco_chain;" \
         "bench_mujoco_chain needs libmujoco-dev)" >&2
    exit 2
  fi
done
for c in "$@"; do
  case "$c" in
    *:*) ;;
    *) echo "chain_vs_mujoco.sh: configuration '$c': expected \"label: key=value ...\"" >&2; exit 2 ;;
  esac
done
mkdir -p "$OUT"
RAW="$OUT/chain_vs_mujoco_raw.txt"
: > "$RAW"
echo "horizon $T s, repeats $R, atol = rtol * $AR; raw lines in $RAW"

# fetalsim at rtol $2 for method label $1 with extra --set arguments after.
fetal() {
  local label="$1" param="$2"; shift 2
  local line
  line=$("$FS" --horizon "$T" --repeats "$REPS" --label "$label" "$@" | grep '^fetalsim ')
  printf '%s\t%s\t%s\n' "$label" "$param" "$line" >> "$RAW"
  echo "  $label $param: ${line#fetalsim }"
}
atol() { /usr/bin/python3 -c "print('%.3g' % ($1 * $AR))"; }

echo "== reference: fetalsim Adams at rtol 1e-12 and 5e-13"
REPS=1
for rt in 1e-12 5e-13; do
  fetal reference "$rt" --set solver.method=adams --set "solver.rtol=$rt" --set "solver.atol=$(atol "$rt")"
done

echo "== equivalence: MuJoCo RK4 at dt $EQ"
"$MJ" --horizon "$T" --repeats 1 --dt "$EQ" | grep '^mujoco ' | while read -r line; do
  printf 'mujoco_fine\t%s\t%s\n' "$(sed 's/.*dt=\([^ ]*\).*/\1/' <<< "$line")" "$line" >> "$RAW"
  echo "  ${line#mujoco }"
done

REPS="$R"
echo "== MuJoCo RK4"
DTS="1e-2,5e-3,2e-3,1e-3,5e-4,2e-4,1e-4,5e-5,2e-5,1e-5"
"$MJ" --horizon "$T" --repeats "$R" --dt "$DTS" | grep '^mujoco ' | while read -r line; do
  printf 'mujoco_rk4\t%s\t%s\n' "$(sed 's/.*dt=\([^ ]*\).*/\1/' <<< "$line")" "$line" >> "$RAW"
  echo "  ${line#mujoco }"
done

RTOLS="1e-3 3e-4 1e-4 3e-5 1e-5 3e-6 1e-6 3e-7 1e-7 3e-8 1e-8 3e-9 1e-9 3e-10 1e-10"
# A configuration: label, then key=value words. Runs over the rtol grid or over its listed key.
config() {
  local label="$1"; shift
  local grid_key="" grid_vals="" sets=()
  for kv in "$@"; do
    if [[ "$kv" == *,* ]]; then
      if [ -n "$grid_key" ]; then
        echo "chain_vs_mujoco.sh: configuration '$label': two keys with lists ($grid_key, ${kv%%=*})" >&2
        exit 2
      fi
      grid_key="${kv%%=*}"; grid_vals="${kv#*=}"
    else
      sets+=(--set "$kv")
    fi
  done
  echo "== fetalsim $label: $*"
  if [ -n "$grid_key" ]; then
    for v in ${grid_vals//,/ }; do fetal "$label" "$v" "${sets[@]}" --set "$grid_key=$v"; done
  else
    for rt in $RTOLS; do
      fetal "$label" "$rt" --set "solver.rtol=$rt" --set "solver.atol=$(atol "$rt")" "${sets[@]}"
    done
  fi
}
config adams solver.method=adams solver.iteration=fixed_point
config adams_newton solver.method=adams solver.iteration=newton
config bdf solver.method=bdf
for c in "$@"; do
  label="${c%%:*}"; rest="${c#*:}"
  # shellcheck disable=SC2086
  config "$label" $rest
done

/usr/bin/python3 bench/chain_vs_mujoco.py "$RAW" "$OUT"
