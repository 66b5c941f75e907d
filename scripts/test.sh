#!/usr/bin/env bash
# Builds everything in build/release and runs every test: the command the README gives.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

scripts/install_deps.sh
cmake --preset release
cmake --build --preset release --parallel 2
ctest --preset release --parallel 2 --output-on-failure
