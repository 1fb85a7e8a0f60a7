#!/usr/bin/env bash
# Shared by run-sample.sh and run-tests.sh: install the Debian packages that are
# missing, configure and build CellFlow in ./build (idempotent).
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(build-essential cmake pkg-config file dpkg-dev pybind11-dev libeigen3-dev libboost-dev libhdf5-dev
          libvtk9-dev libopenmpi-dev openmpi-bin libgtest-dev python3-dev python3-numpy python3-scipy python3-matplotlib
          python3-h5py python3-pytest python3-vtk9 clang-format
          python3-sphinx python3-myst-parser python3-sphinx-rtd-theme
          python3-nbconvert python3-nbclient python3-nbformat python3-ipykernel)
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "Installing Debian packages: ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DPython_EXECUTABLE=/usr/bin/python3 > build.log 2>&1 \
  || { cat build.log; exit 1; }
cmake --build build -j "$(nproc)" >> build.log 2>&1 || { tail -50 build.log; exit 1; }
echo "Built CellFlow in ./build (log: build.log)"
