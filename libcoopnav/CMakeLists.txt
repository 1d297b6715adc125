include(${PROJECT_SOURCE_DIR}/cmake/CoopnavFlags.cmake)

# Every module lives in src/<module>/; new files are picked up without editing this list.
file(GLOB_RECURSE coopnav_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)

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
