# agglo_model: every .cpp in this folder. Headers are included as "model/name.hpp".
file(GLOB AGGLO_MODEL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(agglo_model STATIC ${AGGLO_MODEL_SOURCES})
target_include_directories(agglo_model PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:include/agglo>)
target_link_libraries(agglo_model PRIVATE $<BUILD_INTERFACE:agglo_warnings>)
target_link_libraries(agglo_model PUBLIC GSL::gsl agglo_fftw Eigen3::Eigen nlohmann_json::nlohmann_json ZLIB::ZLIB)
# Position-independent: the Python module (a shared object) links it.
set_target_properties(agglo_model PROPERTIES EXPORT_NAME model POSITION_INDEPENDENT_CODE ON)
# The built-in campaign calibration (`agglo predict --calibration campaign`, model/calibration.hpp):
# validation/campaign/calibration.json embedded as a string, so that an installed agglo needs no
# data folder; editing the file re-runs this configuration.
set(AGGLO_CAMPAIGN_CALIBRATION ${PROJECT_SOURCE_DIR}/validation/campaign/calibration.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${AGGLO_CAMPAIGN_CALIBRATION})
file(READ ${AGGLO_CAMPAIGN_CALIBRATION} AGGLO_CAMPAIGN_CALIBRATION_JSON)
configure_file(campaign_calibration.hpp.in ${CMAKE_BINARY_DIR}/generated/model/campaign_calibration.hpp @ONLY)
target_include_directories(agglo_model PRIVATE $<BUILD_INTERFACE:${CMAKE_BINARY_DIR}/generated>)
