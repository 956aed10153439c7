# agglo_dem: every .cpp in this folder. Headers are included as "dem/name.hpp".
file(GLOB AGGLO_DEM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(agglo_dem STATIC ${AGGLO_DEM_SOURCES})
target_include_directories(agglo_dem PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:include/agglo>)
target_link_libraries(agglo_dem PRIVATE $<BUILD_INTERFACE:agglo_warnings>)
target_link_libraries(agglo_dem PUBLIC agglo_flow agglo_model Eigen3::Eigen agglo_hdf5 nlohmann_json::nlohmann_json)
set_target_properties(agglo_dem PROPERTIES EXPORT_NAME dem)
