# Bilateral teleoperation with jittering delays: the paper's AFTC, the plant, the simulator.
cmake_minimum_required(VERSION 3.25)
project(teleop VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(TELEOP_BUILD_TESTS "Build the tests" ON)
option(TELEOP_BUILD_BENCH "Build the benchmarks (tests/bench)" ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(TeleopWarnings)

# Debian 12 packages only (deploy/bootstrap.sh); nothing is downloaded at configure time.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)
find_package(Protobuf REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)

add_subdirectory(idl)
add_subdirectory(common)
add_subdirectory(netem)
add_subdirectory(master)
add_subdirectory(slave)

if(TELEOP_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
