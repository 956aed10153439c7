# agglo_model: every .cpp in this folder. Headers are included as "model/name.hpp".
file(GLOB AGGLO_MODEL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(agglo_model STATIC ${AGGLO_MODEL_SOURCES})
target_include_directories(agglo_model PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(agglo_model PRIVATE agglo_warnings)
target_link_libraries(agglo_model PUBLIC GSL::gsl agglo_fftw Eigen3::Eigen nlohmann_json::nlohmann_json ZLIB::ZLIB)
