# libFuzzer targets (AGGLO_FUZZ=ON, Clang): one executable per fuzz_*.cpp in build/fuzz/, linked with
# the agglo libraries, which AGGLO_FUZZ instruments with ASan and UBSan. tests/fuzz/run.sh runs them
# for a bounded time each on seed corpora made from the repository's own files.
file(GLOB fuzz_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(source IN LISTS fuzz_sources)
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE agglo_cli agglo_warnings)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
endforeach()
