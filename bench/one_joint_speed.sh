#!/usr/bin/env bash
# The one-joint model's speed target (issue 10: 50x real time over a 1,000 s run on one core):
# a run of scenarios/simple_uneven.toml (or SCENARIO) with the scenario's own solver settings
# for DURATION simulated seconds, its speed line (simulated s per wall s, steps and RHS
# evaluations per simulated s) and the run's CPU time, then bench_engine's per-stage costs over
# its first 5 s. Prints figures; not a test.
# usage: bash bench/one_joint_speed.sh [BUILD_DIR=build] [DURATION=1000] [SCENARIO=scenarios/simple_uneven.toml]
set -euo pipefail
cd "$(dirname "$0")/.."
B="${1:-build}"; DUR="${2:-1000}"; SCEN="${3:-scenarios/simple_uneven.toml}"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
/usr/bin/time -f "cpu: %U s user + %S s system, %e s wall" "$B/fetalsim" run "$SCEN" --out "$out/run" --duration "$DUR" --quiet 2>&1 \
  | grep -E "^(solver|speed|cpu):"
cpu=$(/usr/bin/python3 - "$out/run/results.h5" <<'PY'
import sys, h5py
with h5py.File(sys.argv[1], "r") as f:
    cols = [c.decode() if isinstance(c, bytes) else str(c) for c in f["solver"].attrs["columns"]]
    s = dict(zip(cols, f["solver/stats"][-1]))
print(f"steps per simulated s {s['steps'] / s['t']:.1f}, RHS evaluations per simulated s {s['rhs_evals'] / s['t']:.1f}")
PY
)
echo "$cpu"
"$B/bench/bench_engine" "$SCEN" 2000 5 | tail -20
