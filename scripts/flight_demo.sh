#!/usr/bin/env bash
# Flies examples/02_moving_waypoint.cpp (one waypoint moved outside the security zone: regeneration
# and swap; one moved inside it: a Gaussian modifier) and plots it with scripts/plot_flight.py.
# Usage: scripts/flight_demo.sh   (output: build/release/flight-demo/, CSV files and PNGs)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

scripts/install_deps.sh   # build tools, libraries, python3-matplotlib and python3-numpy
cmake --preset release
cmake --build --preset release --parallel 2 --target example_02_moving_waypoint

out="$PWD/build/release/flight-demo"
build/release/examples/example_02_moving_waypoint "$out"

# The Debian packages install matplotlib for /usr/bin/python3; a python3 earlier on PATH (pyenv,
# a virtualenv) may lack it.
python=python3
if ! "$python" -c 'import matplotlib, numpy' 2>/dev/null; then python=/usr/bin/python3; fi
"$python" scripts/plot_flight.py "$out" | sed 's/^/plot: /'
