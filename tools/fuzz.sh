#!/usr/bin/env bash
# Fuzzes the input readers: builds the fuzz targets with clang++, libFuzzer, ASan and UBSan in
# build-fuzz/ (tests/fuzz, CMake option FETALSIM_FUZZ) and runs each for SECONDS (default 30)
# from the seed corpus tests/fuzz/corpus/<target>/ (new inputs go to build-fuzz/corpus/).
# Exits non-zero on a crash, an escaped non-InputError exception, a leak, undefined behaviour,
# a timeout (one input over 30 s) or an out-of-memory (2 GB); the input is saved as
# build-fuzz/<target>-crash-*. Add it to tests/fuzz/corpus/<target>/ once fixed.
#   tools/fuzz.sh [SECONDS] [TARGET...]      TARGET: scenario, model, mjcf (default all)
# libFuzzer's generator is seeded (FUZZ_SEED, default 1), so a run is repeatable up to how
# many inputs the time allows.
set -euo pipefail
cd "$(dirname "$0")/.."
secs="${1:-30}"
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(scenario model mjcf)
command -v clang++ > /dev/null || { echo "fuzz.sh: clang++ is missing (tools/install_deps.sh installs it)"; exit 1; }
cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang \
  -DFETALSIM_FUZZ=ON > build-fuzz.log 2>&1 || { tail -40 build-fuzz.log; exit 1; }
build_targets=()
for t in "${targets[@]}"; do build_targets+=("fetalsim_fuzz_$t"); done
cmake --build build-fuzz -j2 --target "${build_targets[@]}" >> build-fuzz.log 2>&1 || { tail -60 build-fuzz.log; exit 1; }
status=0
for t in "${targets[@]}"; do
  dict=tests/fuzz/toml.dict
  [ "$t" = mjcf ] && dict=tests/fuzz/xml.dict
  mkdir -p "build-fuzz/corpus/$t"
  echo "fuzz.sh: $t for $secs s"
  if ! "build-fuzz/fetalsim_fuzz_$t" -seed="${FUZZ_SEED:-1}" -max_total_time="$secs" -timeout=30 -rss_limit_mb=2048 -max_len=65536 \
      -dict="$dict" -print_final_stats=1 -artifact_prefix="build-fuzz/$t-" \
      "build-fuzz/corpus/$t" "tests/fuzz/corpus/$t" > "build-fuzz/$t.log" 2>&1; then
    echo "fuzz.sh: $t FAILED (build-fuzz/$t.log):"
    grep -E "ERROR|SUMMARY|runtime error|uncaught|Test unit written" "build-fuzz/$t.log" | head -20
    status=1
  else
    grep -E "^stat::number_of_executed_units|^Done" "build-fuzz/$t.log" | tr '\n' ' '
    echo
  fi
done
exit $status
