#!/usr/bin/env bash
# Installs the Debian 12 packages shearlab builds against, if any is missing.
# Sourced by setup.sh/quickstart.sh/test.sh; safe to run again (idempotent).
set -euo pipefail

SHEARLAB_PACKAGES=(
  build-essential cmake ninja-build pkg-config git
  libopencv-dev libeigen3-dev libhdf5-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libcli11-dev libfftw3-dev libbenchmark-dev
  libplplot-dev plplot-driver-cairo fonts-dejavu-core libmatio-dev libssl-dev python3 python3-h5py
  chromium
)

missing=()
for p in "${SHEARLAB_PACKAGES[@]}"; do
  dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "shearlab: installing Debian packages: ${missing[*]}" >&2
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  $SUDO apt-get update -q
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
fi
