#!/bin/sh
# Builds benchmarks/peers/am_traj_walks.cpp against an am_traj checkout (its include/ directory
# holds am_traj/am_traj.hpp) and the release build's library, then runs it.
#   scripts/am_traj_table.sh AM_TRAJ_DIR [seeds]
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
peer=${1:?usage: scripts/am_traj_table.sh AM_TRAJ_DIR [seeds]}
build="$root/build/release"
[ -f "$build/libdyntraj.a" ] || { echo "am_traj_table: build first (cmake --preset release && cmake --build build/release)" >&2; exit 1; }
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
c++ -std=c++20 -O3 -DNDEBUG -I "$peer/include" -I "$root/include" -I "$root/benchmarks" \
  -I /usr/include/eigen3 "$root/benchmarks/peers/am_traj_walks.cpp" "$build/libdyntraj.a" \
  -lnlopt -lpthread -o "$out/am_traj_walks"
cpu=$(sed -n 's/^model name[^:]*: //p' /proc/cpuinfo | head -n 1)
load=$(cut -d ' ' -f 1 /proc/loadavg)
echo "Machine: $cpu, $(nproc) cores, $(c++ --version | head -n 1), load average $load at the start."
echo "am_traj: $(git -C "$peer" rev-parse --short HEAD 2>/dev/null || echo "not a git checkout")"
"$out/am_traj_walks" "${2:-5}"
