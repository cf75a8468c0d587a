# A tiny project that uses an installed dexphase the way a user's project would:
# find_package(dexphase), link dexphase::control. Built and run by the ctest test
# `install_consumer` (run_install_consumer.cmake) against `cmake --install` of the build.
cmake_minimum_required(VERSION 3.22)
project(dexphase_install_consumer LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(dexphase 0.1 REQUIRED)

add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE dexphase::control)
