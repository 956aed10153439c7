# A project outside agglo's tree that uses the installed package (tests/install/check_install.cmake).
cmake_minimum_required(VERSION 3.25)
project(agglo_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(agglo 0.1 REQUIRED CONFIG)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE agglo::model)
