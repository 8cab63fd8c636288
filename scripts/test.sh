#!/usr/bin/env bash
# Installs what is missing, builds in Release and runs the whole test suite
# through CTest. The README's second command; .ci/run calls it.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
BUILD_DIR=${SHEARLAB_BUILD_DIR:-build}
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "${SHEARLAB_JOBS:-$(nproc)}" "$@"
