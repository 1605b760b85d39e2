#!/usr/bin/env bash
# Newton's block Jacobian with linearised or full columns (docs/integrators.md, "The Jacobian's
# columns"): the alive fetus from its start, per seed and Jacobian age, both column kinds with
# the same binary; prints steps, Newton iterations per step, convergence failures, Jacobians,
# RHS evaluations and the thread's CPU time (build/bench/step_diagnosis's counters).
# usage: tools/jacobian_columns.sh OUT [DURATION=5] [SEEDS="1 2"] [AGES="51 200"]
#        (STEP_DIAGNOSIS: the binary, default build/bench/step_diagnosis)
set -euo pipefail
OUT="$1"; DUR="${2:-5}"; SEEDS="${3:-1 2}"; AGES="${4:-51 200}"
SRC="$(cd "$(dirname "$0")/.." && pwd)"
BIN="${STEP_DIAGNOSIS:-$SRC/build/bench/step_diagnosis}"
mkdir -p "$OUT"
for seed in $SEEDS; do
  for age in $AGES; do
    for cols in full linearised; do
      log="$OUT/s${seed}_a${age}_${cols}.log"
      [ -s "$log" ] || "$BIN" "$SRC/scenarios/fetus_alive_tpd.toml" "$DUR" --set run.seed="$seed" \
        --set solver.jacobian_max_age="$age" --set solver.jacobian_columns="$cols" > "$log" 2>&1
    done
  done
done
/usr/bin/python3 - "$OUT" "$SEEDS" "$AGES" <<'PY'
import re, sys
out, seeds, ages = sys.argv[1], sys.argv[2].split(), sys.argv[3].split()
print("| seed | Jacobian kept for | columns | steps | iterations per step | convergence failures | Jacobians | RHS evaluations | CPU s |")
print("|---|---|---|---|---|---|---|---|---|")
for s in seeds:
    for a in ages:
        for c in ("full", "linearised"):
            t = open(f"{out}/s{s}_a{a}_{c}.log").read()
            m = re.search(r"solver: (\d+) steps, (\d+) RHS evaluations.*?iterations (\d+), convergence failures (\d+).*?"
                          r"Jacobian evaluations (\d+).*?; ([\d.]+) CPU s", t)
            st, rhs, it, cf, jac, cpu = m.groups()
            print(f"| {s} | {a} steps | {c} | {st} | {int(it) / int(st):.3f} | {cf} | {jac} | {rhs} | {cpu} |")
PY
