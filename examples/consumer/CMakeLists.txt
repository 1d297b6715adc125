# A project that uses an installed libcoopnav, the way a researcher's code would.
#   cmake -S examples/consumer -B build-consumer -DCMAKE_PREFIX_PATH=/path/to/prefix
cmake_minimum_required(VERSION 3.20)
project(coopnav_consumer LANGUAGES CXX)
find_package(coopnav CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE coopnav::coopnav)
