# libFuzzer targets for the input loaders (COOPNAV_FUZZ=ON; clang only). Configure a separate
# build directory so the library is instrumented as well:
#   cmake -S . -B build-fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
#         -DCOOPNAV_FUZZ=ON -DCOOPNAV_SANITIZE=address,undefined -DCOOPNAV_BUILD_TESTS=OFF
# test/fuzz/run_fuzzers.sh SECONDS does this and runs every target.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "COOPNAV_FUZZ=ON needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
endif()
if(NOT COOPNAV_SANITIZE MATCHES "address")
  message(WARNING "COOPNAV_FUZZ=ON without COOPNAV_SANITIZE=address,undefined: the library is not instrumented")
endif()
include(${PROJECT_SOURCE_DIR}/cmake/CoopnavFlags.cmake)
# Coverage feedback from the library itself (the loaders live there), not just the harnesses.
target_compile_options(coopnav PRIVATE -fsanitize=fuzzer-no-link)
foreach(target scenario train_config safetensors)
  add_executable(coopnav_fuzz_${target} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${target}.cpp)
  coopnav_target_flags(coopnav_fuzz_${target})
  target_compile_options(coopnav_fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined -fno-omit-frame-pointer)
  target_link_options(coopnav_fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(coopnav_fuzz_${target} PRIVATE coopnav)
  target_include_directories(coopnav_fuzz_${target} PRIVATE ${PROJECT_SOURCE_DIR}/libcoopnav/src)
endforeach()
