# Every dependency is a Debian 12 package; .ci/bootstrap installs them.
find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(GSL REQUIRED)
find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(ZLIB REQUIRED)  # gzip-compressed event logs (model/compressed_text.hpp) and the CRC-32 of sealed HDF5 files (flow/sealed_hdf5.hpp)

# Debian's libfftw3-dev ships pkg-config files but no CMake package.
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
find_library(FFTW3_THREADS_LIBRARY NAMES fftw3_threads REQUIRED)
add_library(agglo_fftw INTERFACE)
target_link_libraries(agglo_fftw INTERFACE ${FFTW3_THREADS_LIBRARY} PkgConfig::FFTW3 Threads::Threads)

add_library(agglo_hdf5 INTERFACE)
target_include_directories(agglo_hdf5 SYSTEM INTERFACE ${HDF5_INCLUDE_DIRS})
target_link_libraries(agglo_hdf5 INTERFACE ${HDF5_C_LIBRARIES})
target_compile_definitions(agglo_hdf5 INTERFACE ${HDF5_DEFINITIONS})

if(AGGLO_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(AGGLO_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()
