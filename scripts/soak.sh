#!/usr/bin/env bash
# Soak test, not in CI: builds benchmarks/soak.cpp in Release (build/release) and flies one simulated
# hour of DynamicTrajectory (evaluate at 1 kHz, modify_waypoint at 30 Hz, a looping circuit appended
# as it is passed), printing per 5-minute block evaluate's latency, the live modifier and waypoint
# counts, the stats and RSS. Exits non-zero if anything grew or evaluate was ever not finite.
#
#   scripts/soak.sh [--minutes N] [--no-moves]     (default: 60 simulated minutes, ~4 min wall time)
#
# Environment: SOAK_JOBS (build parallelism, default 2).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

scripts/install_deps.sh
cmake --preset release >/dev/null
cmake --build --preset release --parallel "${SOAK_JOBS:-2}" --target soak
build/release/benchmarks/soak "$@"
