# Each bench/bench_*.cpp is one Google Benchmark program (or a plain program that prints figures).
file(GLOB AGGLO_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${AGGLO_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE agglo_cli benchmark::benchmark agglo_warnings)
  target_compile_definitions(${name} PRIVATE AGGLO_BINARY="$<TARGET_FILE:agglo>")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
endforeach()
