#!/usr/bin/env bash
# Builds the suite a second time with AddressSanitizer, UndefinedBehaviorSanitizer
# and LeakSanitizer (build-asan/, RelWithDebInfo) and runs it; .ci/run calls it
# after scripts/test.sh. Tests labelled `long` (DEM simulations of tens of
# seconds that the instrumented engine makes minutes long) are left to the
# Release run. Extra arguments go to ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh
BUILD_DIR=${SHEARLAB_SANITIZE_BUILD_DIR:-build-asan}
JOBS=${SHEARLAB_JOBS:-$(nproc)}
if [ ! -f "$BUILD_DIR/build.ninja" ]; then
  cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSHEARLAB_SANITIZE=ON \
    -DSHEARLAB_BUILD_BENCH=OFF
fi
cmake --build "$BUILD_DIR" -j "$JOBS"
# Any report fails the test that caused it: the process aborts (a CLI run then
# exits on a signal, which the tests count as a failure).
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export LSAN_OPTIONS="suppressions=$PWD/.ci/lsan.supp:print_suppressions=0${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS" -LE long "$@"
