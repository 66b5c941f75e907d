#!/usr/bin/env bash
# Builds the libFuzzer targets (`cmake --preset fuzz`: clang, ASan + UBSan, build/fuzz) and runs each
# tests/fuzz/fuzz_NAME.cpp for SECONDS (default 60) from its committed seed corpus
# tests/fuzz/corpus/NAME/, then prints executions and corpus size per target.
#
#   scripts/fuzz.sh [SECONDS]
#
# New corpus units go to build/fuzz/corpus/NAME/ (the committed corpus is only read; copy an input
# there by hand when it is worth keeping), crashes to build/fuzz/artifacts/NAME/. Exits non-zero if
# any target fails; rerun a crash with build/fuzz/tests/fuzz/fuzz_NAME ARTIFACT.
# Environment: FUZZ_JOBS (build parallelism, default 2), DYNTRAJ_FUZZ_STRICT=1 (see fuzz_solve.cpp).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

seconds=${1:-60}
if ! [[ $seconds =~ ^[0-9]+$ ]] || ((seconds < 1)); then
  echo "usage: scripts/fuzz.sh [SECONDS]   (SECONDS per target, a positive integer)" >&2
  exit 2
fi

cmake --preset fuzz >/dev/null
cmake --build --preset fuzz --parallel "${FUZZ_JOBS:-2}"

bin=build/fuzz/tests/fuzz
results=()
failed=0
for source in tests/fuzz/fuzz_*.cpp; do
  name=$(basename "$source" .cpp)
  short=${name#fuzz_}
  seeds=tests/fuzz/corpus/$short
  work=build/fuzz/corpus/$short
  artifacts=build/fuzz/artifacts/$short
  log=build/fuzz/$name.log
  mkdir -p "$work" "$artifacts" "$seeds"
  options=(-max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=1024
           -print_final_stats=1 -artifact_prefix="$artifacts/")
  if [[ -f tests/fuzz/$short.dict ]]; then options+=(-dict="tests/fuzz/$short.dict"); fi

  echo "==== $name: ${seconds} s (log: $log) ===="
  status=ok
  if ! "$bin/$name" "${options[@]}" "$work" "$seeds" >"$log" 2>&1; then
    status=FAILED
    failed=1
    grep -a -E 'ERROR|SUMMARY|fuzz_[a-z]+:|Test unit written' "$log" | head -n 20 || true
  fi
  # libFuzzer's own figures: executions from the final stats, corpus from the last status line.
  execs=$(grep -a -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || true)
  rate=$(grep -a -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' || true)
  corpus=$(grep -a -o 'corp: [0-9]*/[0-9]*[a-zA-Z]*' "$log" | tail -n 1 | cut -d' ' -f2 || true)
  results+=("$(printf '%-16s %6ss %12s %8s %14s  %s' "$name" "$seconds" "${execs:-?}" "${rate:-?}" \
                 "${corpus:-?}" "$status")")
done

echo
echo "==== fuzz summary ===="
printf '%-16s %7s %12s %8s %14s  %s\n' target time executions exec/s "corpus(n/size)" status
for line in "${results[@]}"; do echo "$line"; done
exit "$failed"
