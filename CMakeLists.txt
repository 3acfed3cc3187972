# softarm: distributed DDPG training for a two-segment hydraulic soft arm.
cmake_minimum_required(VERSION 3.25)
project(softarm VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SOFTARM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SOFTARM_BUILD_BENCHMARKS "Build Google Benchmark micro-benchmarks" ON)
option(SOFTARM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SOFTARM_NATIVE "Tune code for the build machine (-march=native)" ON)
# With SOFTARM_NATIVE OFF: the instruction set baseline (-march=), e.g. x86-64-v3 for the
# Debian package (deploy/package); empty: the compiler's default (x86-64).
set(SOFTARM_ARCH "" CACHE STRING "-march= baseline when SOFTARM_NATIVE is OFF")
option(SOFTARM_WERROR "Treat compiler warnings as errors" OFF)
# The Python package `softarm` (libs/python, pybind11 from Debian: python3-pybind11,
# python3-dev, python3-numpy). Its extension module links the static libraries, so with
# it every static library is compiled position-independent
# (softarm_position_independent_libraries(), cmake/SoftarmOptions.cmake).
option(SOFTARM_PYTHON "Build the Python package softarm (libs/python)" ON)
# libFuzzer targets (tests/fuzz): clang only, in a build dir of their own
# (tests/fuzz/fuzz.sh makes <build>/fuzz); the normal gcc build is unaffected.
option(SOFTARM_FUZZ "Build the libFuzzer targets of tests/fuzz instead of the suite" OFF)

# Rebuilds of an unchanged tree (CI on a machine that built before) come from the cache.
find_program(SOFTARM_CCACHE ccache)
if(SOFTARM_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  # Paths inside the tree hash relative to it, so every clone and every build dir of it
  # (CI's, the package's, the fuzzers') shares the cache.
  set(CMAKE_C_COMPILER_LAUNCHER ${CMAKE_COMMAND} -E env CCACHE_BASEDIR=${PROJECT_SOURCE_DIR}
                                ${SOFTARM_CCACHE})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CMAKE_COMMAND} -E env CCACHE_BASEDIR=${PROJECT_SOURCE_DIR}
                                  ${SOFTARM_CCACHE})
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(SoftarmOptions)

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Protobuf REQUIRED)
find_package(spdlog REQUIRED)
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(CycloneDDS REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.2 REQUIRED)
find_package(prometheus-cpp REQUIRED)
if(SOFTARM_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  include(GoogleTest)
endif()
if(SOFTARM_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()
if(SOFTARM_PYTHON AND NOT SOFTARM_FUZZ)
  # Debian's interpreter first: a python3 earlier on PATH (pyenv, a venv) lacks Debian's
  # numpy and pytest, and the .deb installs for /usr/bin/python3.
  if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python 3 COMPONENTS Interpreter Development.Module)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 CONFIG)
  if(NOT Python_FOUND OR NOT pybind11_FOUND)
    message(FATAL_ERROR "SOFTARM_PYTHON needs python3-dev and python3-pybind11 (deploy/setup "
                        "installs them), or configure with -DSOFTARM_PYTHON=OFF")
  endif()
endif()

add_subdirectory(proto)
add_subdirectory(libs)
add_subdirectory(services)
# Floor 6 (docs/architecture.md): the Python package, over services/common's run config.
if(SOFTARM_PYTHON AND NOT SOFTARM_FUZZ)
  add_subdirectory(libs/python)
  softarm_position_independent_libraries(${PROJECT_SOURCE_DIR})
endif()
include(SoftarmInstall)
if(SOFTARM_BUILD_TESTS)
  add_subdirectory(tests)
elseif(SOFTARM_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
