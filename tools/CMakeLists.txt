# The agglo program. Each command lives in its own cmd_*.cpp and registers itself with
# AGGLO_COMMAND (command_registry.hpp), so adding a command touches no shared file.
file(GLOB AGGLO_TOOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM AGGLO_TOOL_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(agglo_cli STATIC ${AGGLO_TOOL_SOURCES})
target_include_directories(agglo_cli PUBLIC ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(agglo_cli PUBLIC agglo_model agglo_flow agglo_dem agglo_validation Boost::program_options
                      nlohmann_json::nlohmann_json PRIVATE agglo_warnings)

add_executable(agglo main.cpp)
# Commands register themselves from static objects: link the whole archive so none is dropped.
target_link_libraries(agglo PRIVATE "$<LINK_LIBRARY:WHOLE_ARCHIVE,agglo_cli>" agglo_warnings)
set_target_properties(agglo PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# `agglo validate` finds its data (validation/cases, validation/reference, validation/report) by what
# it holds: in the source folder of a build, or in <prefix>/share/agglo of an installed copy. The two
# folders known at configure time are fall-backs of that search (tools/cmd_validate.cpp).
include(GNUInstallDirs)
set_property(SOURCE cmd_validate.cpp APPEND PROPERTY COMPILE_DEFINITIONS
             AGGLO_BUILD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
             AGGLO_INSTALL_DATA_DIR="${CMAKE_INSTALL_FULL_DATADIR}/agglo")
install(TARGETS agglo RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/validation/cases ${PROJECT_SOURCE_DIR}/validation/reference
                  ${PROJECT_SOURCE_DIR}/validation/report
        DESTINATION ${CMAKE_INSTALL_DATADIR}/agglo/validation)
