cmake_minimum_required(VERSION 3.18...3.31)
project(devcomp LANGUAGES CXX)

option(DEVCOMP_BUILD_PYTHON "Build the devcomp._core Python extension" OFF)
option(DEVCOMP_BUILD_TESTS "Build the C++ tests (GoogleTest, ctest)" OFF)
option(DEVCOMP_BUILD_BENCH "Build the C++ benchmark binary devcomp_bench" OFF)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()

# Debian ships ODE with pkg-config only; wrap it in a namespaced imported target.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET GLOBAL ode>=0.16)
add_library(ODE::ODE ALIAS PkgConfig::ODE)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)

add_library(devcomp_core STATIC
  cpp/devcomp/config.cpp
  cpp/devcomp/development.cpp
  cpp/devcomp/mujoco_episode.cpp
  cpp/devcomp/ode_runtime.cpp
  cpp/devcomp/robot.cpp
  cpp/devcomp/simulate.cpp)
target_include_directories(devcomp_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/cpp)
target_link_libraries(devcomp_core PUBLIC ODE::ODE Eigen3::Eigen Threads::Threads)
# ODE was built for double precision; say so before its headers are read.
target_compile_definitions(devcomp_core PUBLIC dDOUBLE)
# Same results on every machine: no fused multiply-add contraction, no -march.
target_compile_options(devcomp_core PRIVATE -Wall -Wextra -ffp-contract=off)
set_target_properties(devcomp_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

if(DEVCOMP_BUILD_PYTHON)
  find_package(Python 3.10 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG REQUIRED)
  pybind11_add_module(_core MODULE python/src/_core.cpp)
  target_link_libraries(_core PRIVATE devcomp_core)
  install(TARGETS _core LIBRARY DESTINATION devcomp)
endif()

if(DEVCOMP_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_executable(devcomp_tests tests/cpp/test_core.cpp tests/cpp/test_schedules.cpp tests/cpp/test_shapes.cpp)
  target_link_libraries(devcomp_tests PRIVATE devcomp_core GTest::gtest_main)
  gtest_discover_tests(devcomp_tests PROPERTIES LABELS cpp)
endif()

if(DEVCOMP_BUILD_BENCH)
  add_executable(devcomp_bench bench/bench_core.cpp)
  target_link_libraries(devcomp_bench PRIVATE devcomp_core)
endif()
