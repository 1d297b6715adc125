# coopnav-experiment built with MPI against an installed libcoopnav, for the test command's MPI
# step (test/ci_mpi.sh): one translation unit to compile instead of the library again. The
# MPI part is apps/CMakeLists.txt's COOPNAV_MPI branch; a full -DCOOPNAV_MPI=ON build runs the
# same test as cli:experiment_mpi.
#   cmake -S test/mpi -B build-mpi -DCMAKE_PREFIX_PATH=PREFIX
cmake_minimum_required(VERSION 3.20)
project(coopnav_experiment_mpi LANGUAGES CXX)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(COOPNAV_ARCH "x86-64-v3" CACHE STRING "the -march of the installed library's apps (top-level CMakeLists.txt)")
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(coopnav_source_dir ${CMAKE_CURRENT_SOURCE_DIR}/../..)
include(${coopnav_source_dir}/cmake/CoopnavFlags.cmake)

find_package(coopnav CONFIG REQUIRED)
find_package(CLI11 REQUIRED)
find_package(MPI REQUIRED COMPONENTS CXX)
add_executable(coopnav-experiment ${coopnav_source_dir}/apps/experiment.cpp)
coopnav_target_flags(coopnav-experiment)
target_link_libraries(coopnav-experiment PRIVATE coopnav::coopnav CLI11::CLI11 MPI::MPI_CXX)
target_compile_definitions(coopnav-experiment PRIVATE COOPNAV_MPI=1)
