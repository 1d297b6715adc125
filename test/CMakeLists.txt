find_package(Catch2 2.13 REQUIRED)
include(Catch)
include(${PROJECT_SOURCE_DIR}/cmake/CoopnavFlags.cmake)

# One Catch2 main shared by every test program.
add_library(coopnav_catch_main OBJECT catch_main.cpp)
target_link_libraries(coopnav_catch_main PUBLIC Catch2::Catch2)

# Test names must not contain ";" or square brackets: CMake list parsing would split or merge them
# (each half of a split name became a ctest test that matched no test case and passed).
# One test program per module: test/<module>/*_test.cpp -> coopnav_test_<module>.
set_source_files_properties(
  env/allocation_test.cpp nn/steady_state_test.cpp                # operator new replaced
  nn/isa_kernels_test.cpp train/mappo_trainer_test.cpp experiment/runner_test.cpp
  intervention/sensed_map_test.cpp intervention/team_intervention_test.cpp
  PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
file(GLOB module_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir IN LISTS module_dirs)
  if(IS_DIRECTORY ${dir})
    get_filename_component(module ${dir} NAME)
    file(GLOB sources CONFIGURE_DEPENDS ${dir}/*_test.cpp)
    if(module IN_LIST COOPNAV_EXCLUDE_MODULES)
      set(sources "")  # the library was built without that module (libcoopnav/CMakeLists.txt)
    endif()
    if(sources)
      add_executable(coopnav_test_${module} ${sources})
      coopnav_target_flags(coopnav_test_${module})
      target_link_libraries(coopnav_test_${module} PRIVATE coopnav coopnav_catch_main
                            nlohmann_json::nlohmann_json fcl)
      # Tests may reach internal headers (src/) to test internals directly.
      target_include_directories(coopnav_test_${module} PRIVATE ${PROJECT_SOURCE_DIR}/libcoopnav/src
                                 ${CMAKE_CURRENT_SOURCE_DIR})
      target_compile_definitions(coopnav_test_${module} PRIVATE
        COOPNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}" COOPNAV_BINARY_DIR="${PROJECT_BINARY_DIR}")
      # One precompiled header for every test program (same flags, so one is compiled and the
      # others reuse it): Catch2 and Eigen are parsed once instead of in each of the 66 files.
      # Nothing in test/ defines a macro before including them (catch_main.cpp, which defines
      # CATCH_CONFIG_MAIN, is its own target without it).
      if(NOT coopnav_test_pch_owner)
        set(coopnav_test_pch_owner coopnav_test_${module})
        target_precompile_headers(coopnav_test_${module} PRIVATE
          <catch2/catch.hpp> <Eigen/Dense> <algorithm> <cmath> <filesystem> <fstream> <string> <vector>)
      else()
        target_precompile_headers(coopnav_test_${module} REUSE_FROM ${coopnav_test_pch_owner})
      endif()
      # --warn NoTests: a test whose name matches no test case fails instead of passing with
      # nothing run (a name with ";" was split in two such tests, see the note above).
      # Unity build (batches of 8 files): a module's test files share one compile of the
      # templates they instantiate (about 45 % less compile time with the header above). Left
      # out: the two files that replace the global operator new to count allocations, and the
      # files whose file-local helpers share a name with another file's (kPi, Lines, kData, a
      # using-directive); a new clash is a compile error, fixed by a name or by this list.
      set_target_properties(coopnav_test_${module} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 8)
      catch_discover_tests(coopnav_test_${module} TEST_PREFIX "${module}:" EXTRA_ARGS --warn NoTests
                           PROPERTIES TIMEOUT 600)
    endif()
  endif()
endforeach()

# Extra test scripts (consumer build against the installed package, CLI checks).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/scripts.cmake)
  include(${CMAKE_CURRENT_SOURCE_DIR}/scripts.cmake)
endif()

# The nn kernels' ISA dispatch (docs/performance.md, "ISA dispatch"). Where the CPU has AVX-512 the
# tests above run on the AVX-512 kernels; these run the nn, rl and train tests and the
# cross-process determinism trace again on the forced-portable ones (about 10 s in all), and check that no AVX-512 instruction lies outside the
# dispatched copy.
foreach(module nn rl train)
  add_test(NAME isa:${module}_tests_portable COMMAND coopnav_test_${module})
  set_tests_properties(isa:${module}_tests_portable PROPERTIES ENVIRONMENT COOPNAV_ISA=x86-64-v3 TIMEOUT 600)
  if(module STREQUAL "train")
    set_tests_properties(isa:${module}_tests_portable PROPERTIES COST 9)  # seconds; see scripts.cmake
  endif()
endforeach()
if(COOPNAV_BUILD_APPS)
  add_test(NAME isa:determinism_trace_portable COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/determinism_trace.sh ${PROJECT_BINARY_DIR}/apps ${PROJECT_SOURCE_DIR})
  set_tests_properties(isa:determinism_trace_portable PROPERTIES ENVIRONMENT COOPNAV_ISA=x86-64-v3 TIMEOUT 600)
  if(COOPNAV_AVX512_KERNELS)
    add_test(NAME isa:avx512_only_in_kernels COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/isa_dispatch_check.sh $<TARGET_FILE:coopnav-train> $<TARGET_FILE:coopnav-bench>)
    set_tests_properties(isa:avx512_only_in_kernels PROPERTIES COST 10)
  endif()
endif()

# Golden runs (test/golden_runs.sh, docs/golden-runs.md): three short fixed training runs (quick,
# mappo, a filtered curriculum) compared with the fingerprints in test/data/golden/, on the
# portable kernels and, where the build has them, the AVX-512 ones (skipped on a CPU without
# AVX-512, and in a build other than the one the fingerprints name). One test per run and kernel
# set, so that ctest runs them beside the others (about 10-20 s each).
if(COOPNAV_BUILD_APPS)
  set(golden_kernels portable)
  if(COOPNAV_AVX512_KERNELS)
    list(APPEND golden_kernels avx512)
  endif()
  foreach(kernels IN LISTS golden_kernels)
    foreach(run quick mappo curriculum)
      add_test(NAME golden:${run}_${kernels} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/golden_runs.sh --run ${run}
               --kernels ${kernels} ${PROJECT_BINARY_DIR}/apps ${PROJECT_SOURCE_DIR})
      # COST: without timings from an earlier run, ctest starts them first instead of last.
      set_tests_properties(golden:${run}_${kernels} PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77 COST 30)
    endforeach()
  endforeach()
endif()
