# agglo_flow: every .cpp in this folder. Headers are included as "flow/name.hpp".
file(GLOB AGGLO_FLOW_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(agglo_flow STATIC ${AGGLO_FLOW_SOURCES})
target_include_directories(agglo_flow PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:include/agglo>)
target_link_libraries(agglo_flow PRIVATE $<BUILD_INTERFACE:agglo_warnings> ZLIB::ZLIB)
target_link_libraries(agglo_flow PUBLIC agglo_fftw agglo_hdf5 Eigen3::Eigen nlohmann_json::nlohmann_json)
set_target_properties(agglo_flow PROPERTIES EXPORT_NAME flow)
