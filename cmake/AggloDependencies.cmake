# Every dependency is a Debian 12 package; .ci/bootstrap installs them.
find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(GSL REQUIRED)
find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(ZLIB REQUIRED)  # gzip-compressed event logs (model/compressed_text.hpp) and the CRC-32 of sealed HDF5 files (flow/sealed_hdf5.hpp)

# Debian's libfftw3-dev ships pkg-config files but no CMake package.
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
find_library(FFTW3_THREADS_LIBRARY NAMES fftw3_threads REQUIRED)
add_library(agglo_fftw INTERFACE)
target_link_libraries(agglo_fftw INTERFACE ${FFTW3_THREADS_LIBRARY} PkgConfig::FFTW3 Threads::Threads)

# MPI (OpenMPI), FFTW's MPI library and the parallel HDF5: `mpirun -np P agglo flow`
# (flow/slab_decomposition.hpp, flow/slab_hdf5.hpp). On by default when all three are installed
# (Debian: openmpi-bin libopenmpi-dev libfftw3-mpi-dev libhdf5-openmpi-dev); without them, or with
# -DAGGLO_MPI=OFF, agglo is the serial program, unchanged.
find_package(MPI COMPONENTS C QUIET)
find_library(FFTW3_MPI_LIBRARY NAMES fftw3_mpi)
find_path(FFTW3_MPI_INCLUDE_DIR NAMES fftw3-mpi.h)
find_program(AGGLO_H5PCC NAMES h5pcc h5pcc.openmpi)  # the parallel HDF5's compiler wrapper
if(MPI_C_FOUND AND FFTW3_MPI_LIBRARY AND FFTW3_MPI_INCLUDE_DIR AND AGGLO_H5PCC)
  set(agglo_mpi_default ON)
else()
  set(agglo_mpi_default OFF)
endif()
option(AGGLO_MPI "Build agglo flow for MPI ranks (OpenMPI + FFTW-MPI + parallel HDF5; on when all are installed)"
       ${agglo_mpi_default})
if(AGGLO_MPI AND NOT agglo_mpi_default)
  message(FATAL_ERROR "AGGLO_MPI needs MPI (libopenmpi-dev), FFTW's MPI library (libfftw3-mpi-dev) and the parallel "
                      "HDF5 (libhdf5-openmpi-dev); install them or configure with -DAGGLO_MPI=OFF")
endif()
message(STATUS "agglo: MPI ${AGGLO_MPI}")
if(AGGLO_MPI)
  find_program(AGGLO_MPIEXEC NAMES mpiexec mpirun REQUIRED)
  target_include_directories(agglo_fftw SYSTEM INTERFACE ${FFTW3_MPI_INCLUDE_DIR})
  target_link_libraries(agglo_fftw INTERFACE ${FFTW3_MPI_LIBRARY} MPI::MPI_C)
  # The C API only: no deprecated MPI C++ bindings pulled in by mpi.h.
  target_compile_definitions(agglo_fftw INTERFACE AGGLO_HAVE_MPI=1 OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
endif()

# HDF5: the serial library (libhdf5-dev) for the serial program; with AGGLO_MPI the whole program
# links the parallel one (libhdf5-openmpi-dev, h5pcc), whose MPI-IO driver writes the checkpoints of
# P ranks (flow/slab_hdf5.hpp). Everything else opens its files with the default driver, which
# the parallel library keeps.
if(AGGLO_MPI)
  set(HDF5_PREFER_PARALLEL TRUE)
endif()
find_package(HDF5 REQUIRED COMPONENTS C)
if(AGGLO_MPI AND NOT HDF5_IS_PARALLEL)
  list(GET HDF5_C_LIBRARIES 0 agglo_hdf5_found)
  message(FATAL_ERROR "AGGLO_MPI needs the parallel HDF5 library (Debian: libhdf5-openmpi-dev), found the serial "
                      "one only (${agglo_hdf5_found}); install it (a build folder configured before keeps the "
                      "serial h5cc in its cache: configure it afresh) or configure with -DAGGLO_MPI=OFF")
endif()
add_library(agglo_hdf5 INTERFACE)
target_include_directories(agglo_hdf5 SYSTEM INTERFACE ${HDF5_INCLUDE_DIRS})
target_link_libraries(agglo_hdf5 INTERFACE ${HDF5_C_LIBRARIES})
target_compile_definitions(agglo_hdf5 INTERFACE ${HDF5_DEFINITIONS})
if(AGGLO_MPI)
  target_link_libraries(agglo_hdf5 INTERFACE MPI::MPI_C)  # the parallel hdf5.h includes mpi.h
  target_compile_definitions(agglo_hdf5 INTERFACE OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
endif()

if(AGGLO_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(AGGLO_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()
