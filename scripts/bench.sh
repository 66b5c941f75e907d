#!/usr/bin/env bash
# Builds the benchmarks in Release and prints a Markdown table of every bench_* program
# (scripts/bench_table.py; extra arguments go to it, e.g. --repetitions 10 or --filter Solve).
#   DYNTRAJ_BENCH_BUILD  build directory (default build/bench)
#   JOBS                 parallel build jobs (default 2)
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${DYNTRAJ_BENCH_BUILD:-$root/build/bench}

cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DDYNTRAJ_BUILD_TESTS=OFF \
  -DDYNTRAJ_BUILD_BENCHMARKS=ON -DDYNTRAJ_BUILD_TOOLS=OFF -DDYNTRAJ_BUILD_EXAMPLES=OFF >/dev/null

targets=()
for source in "$root"/benchmarks/bench_*.cpp; do
  targets+=("$(basename "$source" .cpp)")
done
cmake --build "$build" -j "${JOBS:-2}" --target "${targets[@]}" >&2  # stdout carries only the table

executables=()
for target in "${targets[@]}"; do
  executables+=("$build/benchmarks/$target")
done
python3 "$root/scripts/bench_table.py" "$@" "${executables[@]}"
