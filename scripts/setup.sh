#!/usr/bin/env bash
# Installs the Debian packages hopperdem needs and builds it (Release) into build/, with the
# Python module for Debian's /usr/bin/python3 (docs/python.md). --packages-only: the packages.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install-packages.sh g++ cmake ninja-build pkg-config libtomlplusplus-dev libcli11-dev \
  nlohmann-json3-dev libfmt-dev libhwy-dev zlib1g-dev libgtest-dev libgmock-dev libbenchmark-dev python3-matplotlib python3-numpy python3-pandas \
  libopenmpi-dev openmpi-bin libassimp-dev pybind11-dev python3-dev python3-pytest
[ "${1:-}" != --packages-only ] || exit 0

cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build

# `import hopperdem` from any folder: build/python on the path of Debian's python3, as a
# .pth file in this user's site-packages (what `pip install --user -e` would write).
site=$(/usr/bin/python3 -c 'import site; print(site.getusersitepackages())')
mkdir -p "$site"
echo "$(pwd)/build/python" > "$site/hopperdem.pth"
