# libFuzzer targets (configure with AGGLO_FUZZ=ON and clang: CC=clang CXX=clang++; the top-level
# CMakeLists.txt then builds everything with ASan and UBSan). Run one for a bounded time:
#   build-fuzz/tests/fuzz/fuzz_checkpoint_flow CORPUS_DIR -max_total_time=180
# Each section below is one group of targets with its own seed corpus.

# ---- checkpoint readers: fuzz_checkpoint_flow, fuzz_checkpoint_dnsdem ----------------------------
# Seed corpus: tests/fuzz/checkpoint_corpus.sh AGGLO CORPUS_DIR writes small real checkpoints;
# tests/fuzz/run_checkpoint_fuzzers.sh AGGLO FUZZ_BUILD_DIR [SECONDS] makes it and runs both.
foreach(reader flow dnsdem)
  add_executable(fuzz_checkpoint_${reader} fuzz_checkpoint_${reader}.cpp)
  target_link_libraries(fuzz_checkpoint_${reader} PRIVATE agglo_dem agglo_flow)
  target_link_options(fuzz_checkpoint_${reader} PRIVATE -fsanitize=fuzzer)
endforeach()
# ---- end of the checkpoint readers ----------------------------------------------------------------
