#!/usr/bin/env bash
# Flies one moving-gate race (speed limit 10 m/s, 0.5 s added computation delay, strategy `full`)
# with `dyntraj race` and prints where its summary, CSV logs and plots are.
# Usage: scripts/race_demo.sh [OUT_DIR] [extra `dyntraj race` options]   (default OUT_DIR: build/release/race-demo)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

out="${1:-build/release/race-demo}"
shift || true
scripts/install_deps.sh   # build tools, libraries, python3-matplotlib for the plots
cmake --preset release
cmake --build --preset release --parallel 2 --target dyntraj_cli
build/release/tools/dyntraj/dyntraj race --speed 10 --delay 0.5 --strategy full --seed 1 \
  --out "$out" "$@"
echo "summary:  $out/summary.json (printed above), details in $out/details.json"
echo "logs:     $out/trajectory.csv, $out/events.csv, $out/gates.csv, $out/gate_motion.csv"
for plot in track_top_view track_side_view references; do
  if [[ -f "$out/$plot.png" ]]; then echo "plot:     $out/$plot.png"; fi
done
