cmake_minimum_required(VERSION 3.20)
project(MonoTag VERSION 0.1.0 LANGUAGES CXX)

# Module layering (a DAG; each folder is one target, see docs/architecture.md):
#   core -> frontend -> (plugins, backend) -> tracker -> tools/output -> tools/run -> tools/cli
#   core -> tools/eval, tools/synth (the renderer: core, frontend)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(MONOTAG_BUILD_TESTS "Build the GoogleTest suites" ON)
option(MONOTAG_BUILD_BENCHMARKS "Build the speed/accuracy benchmarks" ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d features2d aruco)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(Ceres 2.1 REQUIRED)
find_package(yaml-cpp REQUIRED)  # Kalibr camchain files

# Warnings per target, never global flags.
add_library(monotag_warnings INTERFACE)
target_compile_options(monotag_warnings INTERFACE -Wall -Wextra -Wpedantic)

add_subdirectory(core)
add_subdirectory(frontend)
add_subdirectory(plugins)
add_subdirectory(backend)
add_subdirectory(tracker)
add_subdirectory(calib)
add_subdirectory(tools/eval)
add_subdirectory(tools/export)
add_subdirectory(tools/output)
add_subdirectory(tools/run)
add_subdirectory(tools/synth)
add_subdirectory(tools/cli)

if(MONOTAG_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

if(MONOTAG_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
