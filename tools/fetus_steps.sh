#!/usr/bin/env bash
# The passive fetus's steps and accuracy (docs/integrators.md, "What sets the passive fetus's
# step"): scenarios/fetus_tpd.toml over its 1.5 s script at its own setting (the speeds'
# absolute tolerance 1e-6), with every absolute tolerance 1e-8 (solver.block_atol empty), and a
# reference at rtol 1e-8, atol 1e-10; the table of tools/skin_resolution.py against the
# reference (steps, CPU, the end sites' largest distance, contact forces and areas).
# usage: tools/fetus_steps.sh OUT [DURATION]   (FETALSIM_BIN: the binary, default build/fetalsim)
set -euo pipefail
OUT="$1"; DUR="${2:-1.5}"
SRC="$(cd "$(dirname "$0")/.." && pwd)"
. "$SRC/tools/fetus_runs.sh"
run reference --set solver.rtol=1e-8 --set solver.atol=1e-10 --set solver.block_atol=
run default
run atol1e-8 --set solver.block_atol=
/usr/bin/python3 "$SRC/tools/skin_resolution.py" runs "$OUT" reference default atol1e-8
