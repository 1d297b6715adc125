cmake_minimum_required(VERSION 3.20)
project(coopnav VERSION 0.1.0 LANGUAGES CXX)

# Defaults only when we are the top-level project; consumers keep their own settings.
if(PROJECT_IS_TOP_LEVEL AND NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(COOPNAV_BUILD_TESTS "Build the Catch2 test suite" ${PROJECT_IS_TOP_LEVEL})
option(COOPNAV_BUILD_APPS "Build the command-line tools" ${PROJECT_IS_TOP_LEVEL})
option(COOPNAV_BUILD_EXAMPLES "Build the examples" ${PROJECT_IS_TOP_LEVEL})
option(COOPNAV_NATIVE "Compile for this machine's CPU (-march=native), for benchmarks" OFF)
set(COOPNAV_ARCH "x86-64-v3" CACHE STRING "Portable -march level used when COOPNAV_NATIVE is OFF (empty = compiler default)")
option(COOPNAV_DISPATCH "Also compile the nn kernels for AVX-512 (x86-64-v4) and use them when the CPU has it (COOPNAV_ISA, docs/performance.md)" ON)
set(COOPNAV_SANITIZE "" CACHE STRING "Sanitizers to build with, e.g. address,undefined or thread")
option(COOPNAV_MPI "Build coopnav-experiment with MPI: under mpirun the ranks share the plan's cells" OFF)
set(COOPNAV_PYTHON AUTO CACHE STRING "Build the coopnav Python package: ON, OFF or AUTO (on when python3-pybind11 and python3-numpy are installed)")
option(COOPNAV_FUZZ "Build the libFuzzer targets in test/fuzz (clang; use with COOPNAV_SANITIZE=address,undefined)" OFF)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

include(GNUInstallDirs)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(fcl REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(Threads REQUIRED)

# Flags that apply to the project's own targets only (never global).
add_library(coopnav_flags INTERFACE)
target_compile_options(coopnav_flags INTERFACE -Wall -Wextra -Wno-unused-parameter)
if(COOPNAV_NATIVE)
  target_compile_options(coopnav_flags INTERFACE -march=native)
elseif(COOPNAV_ARCH)
  target_compile_options(coopnav_flags INTERFACE -march=${COOPNAV_ARCH})
endif()
if(COOPNAV_SANITIZE)
  target_compile_options(coopnav_flags INTERFACE -fsanitize=${COOPNAV_SANITIZE} -fno-omit-frame-pointer)
  target_link_options(coopnav_flags INTERFACE -fsanitize=${COOPNAV_SANITIZE})
endif()

add_subdirectory(libcoopnav)

if(COOPNAV_BUILD_APPS)
  add_subdirectory(apps)
endif()
if(COOPNAV_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
# The Python package (python/, docs/python.md); a sanitizer build's library cannot be loaded by
# an uninstrumented interpreter.
if(NOT COOPNAV_SANITIZE)
  add_subdirectory(python)
endif()
if(COOPNAV_BUILD_TESTS)
  enable_testing()
  add_subdirectory(test)
endif()
if(COOPNAV_FUZZ)
  add_subdirectory(test/fuzz)
endif()
