#!/usr/bin/env bash
# PIV benchmark: FFT backends, speed on the real OpenPIV pairs and a
# 1024x1024 synthetic pair beside OpenPIV's published figures, and the
# speed-accuracy table on ../shared/data/piv_synthetic (the parts that need
# ../shared are skipped with a message when it is absent).
set -euo pipefail
build="${BUILD_DIR:?}"
cmake --build "$build" -j"${JOBS:-2}" --target bench_piv bench_fft >/dev/null
"$build/bench/piv/bench_fft"
"$build/bench/piv/bench_piv" "$@"
