#!/usr/bin/env bash
# Quick start, command 1: install the dependencies, build, run the default scenario (20 s of
# the one-joint model) into runs/default (results, checkpoints, provenance), draw its time-series
# figures (runs/default/figures) and its analysis (runs/default/analysis: M10 Fig. 8-9).
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install_deps.sh
bash tools/build.sh
rm -rf runs/default
build/fetalsim run scenarios/default.toml --out runs/default
# Debian's interpreter: the numpy, matplotlib and h5py installed above are its packages.
/usr/bin/python3 tools/plot_run.py runs/default
build/fetalsim analyze runs/default --from 10 --to 20
