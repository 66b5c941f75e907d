#!/usr/bin/env bash
# Builds the dyntraj tool and solves the example gate course: a summary of the minimum-snap
# trajectory through examples/data/gates.json.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

scripts/install_deps.sh
cmake --preset release
cmake --build --preset release --parallel 2 --target dyntraj_cli
build/release/tools/dyntraj/dyntraj solve examples/data/gates.json | python3 scripts/summarize_solve.py
