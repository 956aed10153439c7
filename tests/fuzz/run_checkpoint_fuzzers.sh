#!/usr/bin/env bash
# Runs the checkpoint fuzz targets for a bounded time each, from a fresh seed corpus.
#   tests/fuzz/run_checkpoint_fuzzers.sh AGGLO FUZZ_BUILD_DIR [SECONDS] [WORK_DIR]
# AGGLO writes the seed corpus (any build of agglo); FUZZ_BUILD_DIR is a build configured with
# CC=clang CXX=clang++ -DAGGLO_FUZZ=ON. Findings go to WORK_DIR/artifacts/, the logs to WORK_DIR.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
agglo=$1
build=$2
seconds=${3:-180}
work=${4:-$(mktemp -d)}
mkdir -p "$work/artifacts"
"$here/checkpoint_corpus.sh" "$agglo" "$work/corpus" > /dev/null
# HDF5 1.10 leaks inside H5Fopen on malformed files (lsan.supp) and asks malloc for absurd sizes
# on damaged metadata, which it handles when malloc returns null.
export LSAN_OPTIONS=suppressions=$here/lsan.supp
export ASAN_OPTIONS=allocator_may_return_null=1
status=0
for reader in flow dnsdem; do
  "$build/fuzz/fuzz_checkpoint_$reader" "$work/corpus/$reader" -max_total_time="$seconds" -timeout=20 \
    -max_len=262144 -artifact_prefix="$work/artifacts/$reader-" -print_final_stats=1 > "$work/$reader.log" 2>&1 || status=1
  echo "fuzz_checkpoint_$reader: $(grep -E '^stat::number_of_executed_units' "$work/$reader.log" | awk '{print $2}') executions," \
       "$(ls "$work/artifacts" | grep -c "^$reader-" || true) findings (log: $work/$reader.log)"
done
exit $status
