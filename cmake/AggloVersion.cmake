# The version string every run writes into its output folder: the project version plus the git
# commit it was built from (or "unknown" outside a checkout).
find_package(Git QUIET)
set(AGGLO_GIT_DESCRIBE "unknown")
if(GIT_FOUND AND EXISTS "${CMAKE_SOURCE_DIR}/.git")
  execute_process(COMMAND ${GIT_EXECUTABLE} describe --always --dirty --tags
                  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                  OUTPUT_VARIABLE AGGLO_GIT_DESCRIBE OUTPUT_STRIP_TRAILING_WHITESPACE
                  ERROR_QUIET)
  if(NOT AGGLO_GIT_DESCRIBE)
    set(AGGLO_GIT_DESCRIBE "unknown")
  endif()
endif()
configure_file(${CMAKE_SOURCE_DIR}/tools/version.hpp.in ${CMAKE_BINARY_DIR}/generated/agglo_version.hpp @ONLY)
