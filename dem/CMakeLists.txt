# agglo_dem: every .cpp in this folder. Headers are included as "dem/name.hpp".
file(GLOB AGGLO_DEM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(agglo_dem STATIC ${AGGLO_DEM_SOURCES})
target_include_directories(agglo_dem PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(agglo_dem PRIVATE agglo_warnings)
target_link_libraries(agglo_dem PUBLIC agglo_flow agglo_model Eigen3::Eigen agglo_hdf5 nlohmann_json::nlohmann_json)
