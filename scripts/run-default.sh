#!/usr/bin/env bash
# Sets everything up and runs the default scenario, the paper's 3D funnel-flow hopper
# (8000 spheres; a few minutes on two cores), into results/paper-3d-ff/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
./build/hopperdem run examples/paper-3d-ff.toml --out results/paper-3d-ff "$@"
