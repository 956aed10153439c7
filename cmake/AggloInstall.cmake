# `cmake --install build --prefix P`: the program (P/bin/agglo), the libraries agglo::model,
# agglo::flow, agglo::dem (P/lib), their headers (P/include/agglo/{model,flow,dem}/*.hpp, included
# as "model/kernel.hpp") and the package config P/lib/cmake/agglo/aggloConfig.cmake, so that
# another CMake project can find_package(agglo) and link agglo::model. The Python module goes to
# P/lib/python3.X/dist-packages (python/CMakeLists.txt).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

install(TARGETS agglo RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# agglo_fftw and agglo_hdf5 are the interface targets of FFTW and HDF5 (cmake/AggloDependencies.cmake).
set_target_properties(agglo_fftw PROPERTIES EXPORT_NAME fftw)
set_target_properties(agglo_hdf5 PROPERTIES EXPORT_NAME hdf5)
install(TARGETS agglo_model agglo_flow agglo_dem agglo_fftw agglo_hdf5 EXPORT aggloTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/agglo)
foreach(module model flow dem)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${module}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/agglo/${module}
          FILES_MATCHING PATTERN "*.hpp")
endforeach()

set(AGGLO_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/agglo)
install(EXPORT aggloTargets NAMESPACE agglo:: DESTINATION ${AGGLO_CMAKE_DIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/aggloConfig.cmake.in ${CMAKE_BINARY_DIR}/aggloConfig.cmake
                              INSTALL_DESTINATION ${AGGLO_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_BINARY_DIR}/aggloConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/aggloConfig.cmake ${CMAKE_BINARY_DIR}/aggloConfigVersion.cmake DESTINATION ${AGGLO_CMAKE_DIR})
