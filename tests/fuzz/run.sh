#!/usr/bin/env bash
# Runs every libFuzzer target of tests/fuzz for a bounded time, one after the other, each on a seed
# corpus of the repository's own files (tests/fuzz/<target>.seeds: one path or glob per line,
# relative to the repository), and prints the executions and findings per target.
#   CC=clang CXX=clang++ cmake -S . -B build-fuzz -DAGGLO_FUZZ=ON -DAGGLO_BUILD_TESTS=OFF -DAGGLO_BUILD_BENCH=OFF
#   cmake --build build-fuzz -j 2
#   tests/fuzz/run.sh build-fuzz [SECONDS_PER_TARGET (default 180)] [TARGET...]
# The corpus grows in BUILD/fuzz/work/<target>/corpus; a crash, leak or timeout is saved as
# BUILD/fuzz/work/<target>/crash-* (leak-*, timeout-*) and makes the script exit 1.
set -uo pipefail
src=$(cd "$(dirname "$0")/../.." && pwd)
build=$(cd "${1:?usage: run.sh BUILD_DIR [SECONDS] [TARGET...]}" && pwd)
seconds=${2:-180}
shift $(($# < 2 ? $# : 2))
targets=("$@")
if ((${#targets[@]} == 0)); then
  # The checkpoint readers need a corpus of real checkpoints: tests/fuzz/run_checkpoint_fuzzers.sh.
  for f in "$src"/tests/fuzz/fuzz_*.cpp; do
    case $(basename "$f") in fuzz_checkpoint_*) ;; *) targets+=("$(basename "$f" .cpp)") ;; esac
  done
fi
status=0
for t in "${targets[@]}"; do
  exe="$build/fuzz/$t"
  [ -x "$exe" ] || { echo "$t: not built ($exe)"; status=1; continue; }
  work="$build/fuzz/work/$t"
  mkdir -p "$work/corpus"
  if [ -f "$src/tests/fuzz/$t.seeds" ]; then
    while read -r pattern; do
      [ -n "$pattern" ] || continue
      for f in $src/$pattern; do [ -f "$f" ] && cp "$f" "$work/corpus/seed_$(basename "$f")"; done
    done < "$src/tests/fuzz/$t.seeds"
  fi
  log="$work/run.log"
  "$exe" "$work/corpus" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=16384 \
    -print_final_stats=1 -artifact_prefix="$work/" > "$log" 2>&1
  rc=$?
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
  findings=$(find "$work" -maxdepth 1 \( -name 'crash-*' -o -name 'leak-*' -o -name 'timeout-*' -o -name 'oom-*' \) | wc -l)
  echo "$t: ${runs:-?} executions in ${seconds} s, exit $rc, $findings finding(s), corpus $(ls "$work/corpus" | wc -l) inputs (log: $log)"
  if ((rc != 0 || findings > 0)); then status=1; fi
done
exit $status
