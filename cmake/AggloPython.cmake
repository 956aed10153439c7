# The Python module (python/): on by default when pybind11 and a Python 3 with NumPy are found.
# Debian's interpreter /usr/bin/python3 is preferred (it has python3-numpy; a python3 earlier on
# PATH, e.g. a pyenv shim, may lack NumPy); give -DPython3_EXECUTABLE=... to choose another.
set(AGGLO_PYTHON_ENABLED OFF)
if(AGGLO_BUILD_PYTHON)
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 QUIET COMPONENTS Interpreter Development.Module NumPy)
  if(Python3_FOUND)
    find_package(pybind11 2.6 CONFIG QUIET)
  endif()
  if(Python3_FOUND AND pybind11_FOUND)
    set(AGGLO_PYTHON_ENABLED ON)
    add_subdirectory(python)
    message(STATUS "agglo: Python module for ${Python3_EXECUTABLE} ${Python3_VERSION} -> ${CMAKE_BINARY_DIR}/python")
  else()
    message(STATUS "agglo: Python module skipped (install pybind11-dev python3-dev python3-numpy, "
                   "or -DAGGLO_BUILD_PYTHON=OFF to silence this)")
  endif()
endif()
