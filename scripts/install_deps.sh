#!/usr/bin/env bash
# Installs, from Debian packages, whatever asyncrl needs and this machine lacks.
# Idempotent: packages already installed are left alone; nothing is downloaded otherwise.
set -euo pipefail

# every package the project needs, in one place
packages=(
  build-essential      # g++ 12
  cmake                # >= 3.25
  ninja-build
  pkg-config
  libeigen3-dev        # all numerics
  libopencv-dev        # preprocessing, rendering, video
  libbox2d-dev         # physics (LunarLander, CarRacing)
  libyaml-cpp-dev      # configs
  nlohmann-json3-dev   # summary.json, eval.json
  libcli11-dev         # command line
  zlib1g-dev           # CRC-32, zlib-compressed checkpoint sections
  libzstd-dev          # zstd-compressed checkpoint sections
  libgtest-dev         # tests
  libgmock-dev
  libbenchmark-dev     # bench/
  python3              # scripts/
  python3-matplotlib   # scripts/plot_run.py
  # the Python module asyncrl (ASYNCRL_WITH_PYTHON) and its tests
  python3-dev
  pybind11-dev
  python3-pybind11
  python3-numpy
  python3-pytest
  libopenmpi-dev       # multi-process training (optional: ASYNCRL_WITH_MPI, docs/DISTRIBUTED.md)
  openmpi-bin          # mpirun, for the mpi tests
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#packages[@]} packages present"
  exit 0
fi

sudo=""
if [ "$(id -u)" -ne 0 ]; then
  sudo="sudo"
fi
echo "install_deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
if ! $sudo apt-get install -y --no-install-recommends "${missing[@]}"; then
  $sudo apt-get update
  $sudo apt-get install -y --no-install-recommends "${missing[@]}"
fi
