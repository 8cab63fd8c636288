#!/usr/bin/env bash
# Strain benchmark: cost per field against grid size and neighbourhood, and
# the noise-resolution trade (strain noise on a zero-strain field with
# PIV-like noise beside the gain on a sinusoidal strain) against the fit size.
set -euo pipefail
build="${BUILD_DIR:?}"
cmake --build "$build" -j"${JOBS:-2}" --target bench_strain >/dev/null
"$build/bench/strain/bench_strain" "$@"
