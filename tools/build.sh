#!/usr/bin/env bash
# Configures (optimised, Release without -DNDEBUG: see CMakeLists.txt) and builds into build/.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release > build.log 2>&1 || { cat build.log; exit 1; }
cmake --build build -j"$(nproc)" >> build.log 2>&1 || { tail -60 build.log; exit 1; }
echo "built build/fetalsim (log: build.log)"
