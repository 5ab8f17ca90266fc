#!/usr/bin/env bash
# Sets everything up and runs the fast test suite (the slow validation runs: ctest -L validation).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
ctest --test-dir build --output-on-failure -j"$(nproc)" -LE validation
