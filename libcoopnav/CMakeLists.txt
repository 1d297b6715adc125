include(${PROJECT_SOURCE_DIR}/cmake/CoopnavFlags.cmake)

# Every module lives in src/<module>/; new files are picked up without editing this list.
file(GLOB_RECURSE coopnav_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# A partial library, for a sanitizer build of a few test programs only (test/fuzz/configure.sh
# leaves out `experiment`, which neither its tests nor the fuzz targets link). Empty: every module.
set(COOPNAV_EXCLUDE_MODULES "" CACHE STRING "Library modules (src/<module>) not to compile: only for a build of test programs that do not use them")
foreach(module IN LISTS COOPNAV_EXCLUDE_MODULES)
  list(FILTER coopnav_sources EXCLUDE REGEX "/src/${module}/")
endforeach()

# Built-in scenarios compiled into the library.
file(GLOB scenario_json CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/data/scenarios/*.json)
set(embedded_cpp ${CMAKE_CURRENT_BINARY_DIR}/generated/builtin_scenarios.cpp)
add_custom_command(
  OUTPUT ${embedded_cpp}
  COMMAND ${CMAKE_COMMAND} -DSCENARIO_DIR=${PROJECT_SOURCE_DIR}/data/scenarios -DOUTPUT=${embedded_cpp}
          -P ${PROJECT_SOURCE_DIR}/cmake/EmbedScenarios.cmake
  DEPENDS ${scenario_json} ${PROJECT_SOURCE_DIR}/cmake/EmbedScenarios.cmake
  COMMENT "Embedding built-in scenarios")

# The replay page's HTML template, edited as src/task/replay_page.html (task/replay.hpp).
set(replay_page ${CMAKE_CURRENT_SOURCE_DIR}/src/task/replay_page.html)
set(replay_page_cpp ${CMAKE_CURRENT_BINARY_DIR}/generated/replay_page.cpp)
add_custom_command(
  OUTPUT ${replay_page_cpp}
  COMMAND ${CMAKE_COMMAND} -DINPUT=${replay_page} -DOUTPUT=${replay_page_cpp} -DFUNCTION=ReplayPageTemplate
          -DHEADER=task/replay_page.hpp -P ${PROJECT_SOURCE_DIR}/cmake/EmbedTextFile.cmake
  DEPENDS ${replay_page} ${PROJECT_SOURCE_DIR}/cmake/EmbedTextFile.cmake
  COMMENT "Embedding the replay page template")

configure_file(${CMAKE_CURRENT_SOURCE_DIR}/src/core/version.hpp.in
               ${CMAKE_CURRENT_BINARY_DIR}/generated/coopnav_version_gen.hpp @ONLY)

add_library(coopnav ${coopnav_sources} ${embedded_cpp} ${replay_page_cpp})

# Runtime ISA dispatch of the nn kernels (src/nn/isa_kernels.hpp): src/nn/isa_kernels_v4.cpp is
# their AVX-512 copy, compiled with -march=x86-64-v4 in the same library and run only when the
# CPU reports AVX-512 (COOPNAV_ISA chooses otherwise). x86-64 with GCC or Clang only, and not in a
# native build, whose portable copy already targets this CPU.
include(CheckCXXCompilerFlag)
set(coopnav_avx512_kernels OFF)
if(COOPNAV_DISPATCH AND NOT COOPNAV_NATIVE AND CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$"
   AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  check_cxx_compiler_flag(-march=x86-64-v4 coopnav_has_march_v4)
  if(coopnav_has_march_v4)
    set(coopnav_avx512_kernels ON)
    # Source options come after the target's own -march on the command line, so they win.
    set_source_files_properties(src/nn/isa_kernels_v4.cpp PROPERTIES
      COMPILE_OPTIONS "-march=x86-64-v4;$<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized;-Wno-uninitialized>"
      COMPILE_DEFINITIONS "COOPNAV_AVX512_KERNELS=1")
    # (GCC 12 warns about Eigen's AVX-512 transposes in that file: a known false positive.)
  endif()
endif()
set(COOPNAV_AVX512_KERNELS ${coopnav_avx512_kernels} PARENT_SCOPE)  # test/CMakeLists.txt checks the object
if(COOPNAV_NATIVE)
  set(coopnav_portable_isa native)
elseif(COOPNAV_ARCH)
  set(coopnav_portable_isa ${COOPNAV_ARCH})
else()
  set(coopnav_portable_isa default)
endif()
set_source_files_properties(src/nn/isa_kernels_v3.cpp PROPERTIES
  COMPILE_DEFINITIONS "COOPNAV_PORTABLE_ISA_NAME=\"${coopnav_portable_isa}\"")
message(STATUS "coopnav: nn kernels ${coopnav_portable_isa}, AVX-512 dispatch ${coopnav_avx512_kernels}")
add_library(coopnav::coopnav ALIAS coopnav)
coopnav_target_flags(coopnav)
target_include_directories(coopnav
  PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE
    ${CMAKE_CURRENT_SOURCE_DIR}/src
    ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(coopnav
  PUBLIC Eigen3::Eigen Threads::Threads
  PRIVATE fcl nlohmann_json::nlohmann_json)
target_compile_features(coopnav PUBLIC cxx_std_17)
# Where BuiltinPolicyDir (train/run.hpp) looks for the shipped team: installed, then the source tree.
target_compile_definitions(coopnav PRIVATE COOPNAV_DATA_DIR="${CMAKE_INSTALL_FULL_DATADIR}/coopnav"
                           COOPNAV_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
# Eigen's heap alignment depends on the instruction set (AVX: 32 bytes, AVX-512: 64). Matrices
# cross the library boundary (allocated on one side, freed on the other), so the library and
# every consumer must agree: the value is part of the public interface.
if(COOPNAV_NATIVE)
  set(coopnav_align 64)
else()
  set(coopnav_align 32)
endif()
# Eigen's GEMM keeps its packing blocks on the stack up to this size (default 128 KiB, else a
# malloc per product); the actor's products need a few hundred KiB. Every translation unit that
# instantiates Eigen's GEMM must agree (one definition rule), so it is public too.
target_compile_definitions(coopnav PUBLIC EIGEN_MAX_ALIGN_BYTES=${coopnav_align} EIGEN_STACK_ALLOCATION_LIMIT=2097152)
set_target_properties(coopnav PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})

# ---- install / export ------------------------------------------------------------------------
include(CMakePackageConfigHelpers)
install(TARGETS coopnav EXPORT coopnavTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/coopnav DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT coopnavTargets NAMESPACE coopnav:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/coopnav)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/coopnavConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/coopnavConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/coopnav)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/coopnavConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/coopnavConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/coopnavConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/coopnav)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/data/ DESTINATION ${CMAKE_INSTALL_DATADIR}/coopnav)
