#!/usr/bin/env bash
# Installs the Debian packages hopperdem needs and builds it (Release) into build/.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install-packages.sh g++ cmake ninja-build pkg-config libtomlplusplus-dev libcli11-dev \
  nlohmann-json3-dev libfmt-dev libhwy-dev zlib1g-dev libgtest-dev libgmock-dev libbenchmark-dev python3-matplotlib python3-numpy \
  libopenmpi-dev openmpi-bin libassimp-dev

cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build
