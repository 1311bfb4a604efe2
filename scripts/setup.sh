#!/usr/bin/env bash
# Installs the Debian packages lt3d needs to build, test and run (idempotent; needs root or sudo).
# Each package and why it is here is listed in the README, "Dependencies".
set -euo pipefail

PACKAGES=(
  cmake g++ make pkg-config
  libeigen3-dev
  libopencv-dev
  libopenexr-dev
  libhdf5-dev
  nlohmann-json3-dev
  libtbb-dev
  catch2
  libzip-dev zlib1g-dev
  libcli11-dev
  libfmt-dev
  libtorch-dev libgloo-dev
  libopenblas0-pthread
  libssl-dev
  chromium
  clang libclang-rt-dev
  pybind11-dev python3-pybind11 python3-dev
  python3-numpy python3-pytest
  python3-setuptools python3-wheel python3-venv
)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PACKAGES[@]} packages present"
  exit 0
fi
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "setup: installing ${missing[*]}"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
