#!/usr/bin/env bash
# Quick start, command 2: install the dependencies, build, run the whole test suite (ctest).
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install_deps.sh
bash tools/build.sh
ctest --test-dir build --output-on-failure -j"$(nproc)"
