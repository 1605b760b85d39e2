#!/usr/bin/env bash
# Quick start, command 2: install the dependencies, build, run the whole test suite (ctest).
#
# `bash tools/test.sh --sanitize [ctest arguments]`: the same suite built with AddressSanitizer,
# LeakSanitizer and UndefinedBehaviorSanitizer in build-san/ (log: build-san.log), then run
# under ctest with leak detection on and any finding fatal (a failed test). Without ctest
# arguments it runs the whole suite; pass e.g. `-R cli.resume` to choose tests. Leaks inside
# the uninstrumented system libraries (Simbody, SUNDIALS, HDF5) may be suppressed only in
# tools/lsan.supp (one reason per entry), never in fetalsim's own code. Measured on the 2-core
# machine: the build about 3.7 min from scratch, the suite about 2.5 min.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${1:-}" != "--sanitize" ]; then
  bash tools/install_deps.sh
  bash tools/build.sh
  ctest --test-dir build --output-on-failure -j"$(nproc)"
  exit 0
fi
shift
bash tools/install_deps.sh
# float-cast-overflow (a double out of an integer's range converted to it) is undefined
# behaviour that GCC's -fsanitize=undefined leaves out. -O1 -g1 (line tables only): the
# sanitized build costs about what the optimised one does (-O2 -g: 2.3 times as much).
SAN="-fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all -fno-omit-frame-pointer"
start=$(date +%s)
cmake -S . -B build-san -DCMAKE_BUILD_TYPE=Sanitize \
  -DCMAKE_CXX_FLAGS_SANITIZE="-O1 -g1" -DCMAKE_C_FLAGS_SANITIZE="-O1 -g1" \
  -DCMAKE_CXX_FLAGS="$SAN" -DCMAKE_C_FLAGS="$SAN" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" > build-san.log 2>&1 \
  || { cat build-san.log; exit 1; }
cmake --build build-san -j"$(nproc)" >> build-san.log 2>&1 || { tail -60 build-san.log; exit 1; }
echo "built build-san/ with ASan/LSan/UBSan in $(( $(date +%s) - start )) s (log: build-san.log)"
# A guard against flags that stopped reaching the link: a run without the runtimes finds nothing.
# Not `ldd | grep -q`: under pipefail, grep -q leaving at the first match can end ldd with
# SIGPIPE and fail the guard on a build that is linked (it did, once, in CI).
ldd build-san/fetalsim > build-san/ldd.txt
grep -q libasan build-san/ldd.txt || { echo "build-san/fetalsim is not linked with ASan"; exit 1; }
# halt_on_error and abort_on_error: the first finding ends the process with a non-zero exit
# (a crash for the command-line tests' exit-code checks, a failure for ctest).
# detect_leaks=1 checks at every exit; an exit through _exit (the --abort-after-checkpoint
# of the resume tests, which stands for a kill) skips the check by design.
export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:abort_on_error=1:detect_stack_use_after_return=1:strict_string_checks=1:check_initialization_order=1"
export LSAN_OPTIONS="suppressions=$PWD/tools/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="halt_on_error=1:abort_on_error=1:print_stacktrace=1"
start=$(date +%s)
ctest --test-dir build-san --output-on-failure -j"$(nproc)" "$@"
echo "sanitized tests ran in $(( $(date +%s) - start )) s"
