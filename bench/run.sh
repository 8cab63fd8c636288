#!/usr/bin/env bash
# Builds shearlab in Release and runs the benchmarks: bench/run.sh [module ...]
# (default: every bench/<m>/ that has a run script bench/<m>/run.sh).
# Environment: BUILD_DIR (default build-bench), JOBS (default: nproc).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/.." && pwd)"
build="${BUILD_DIR:-$root/build-bench}"
jobs="${JOBS:-$(nproc)}"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DSHEARLAB_BUILD_BENCH=ON >/dev/null
modules=("$@")
if [ ${#modules[@]} -eq 0 ]; then
  for d in "$here"/*/; do
    m="$(basename "$d")"
    if [ -x "$d/run.sh" ]; then modules+=("$m"); fi
  done
fi
for m in "${modules[@]}"; do
  if [ ! -x "$here/$m/run.sh" ]; then
    echo "bench/run.sh: no benchmark for module '$m' (expected bench/$m/run.sh)" >&2
    exit 2
  fi
  echo "=== bench: $m"
  BUILD_DIR="$build" JOBS="$jobs" "$here/$m/run.sh"
done
