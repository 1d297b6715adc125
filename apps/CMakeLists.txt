include(${PROJECT_SOURCE_DIR}/cmake/CoopnavFlags.cmake)
find_package(CLI11 REQUIRED)

# One small main per CLI: apps/<tool>.cpp -> coopnav-<tool>.
file(GLOB app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src IN LISTS app_sources)
  get_filename_component(tool ${src} NAME_WE)
  add_executable(coopnav-${tool} ${src})
  coopnav_target_flags(coopnav-${tool})
  target_link_libraries(coopnav-${tool} PRIVATE coopnav CLI11::CLI11 nlohmann_json::nlohmann_json)
  target_include_directories(coopnav-${tool} PRIVATE ${PROJECT_SOURCE_DIR}/libcoopnav/src)
  if(tool STREQUAL "bench")
    # The benchmark suites live in bench/; each missing suite falls back to a stub that says so.
    file(GLOB bench_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/bench/*.cpp)
    target_sources(coopnav-${tool} PRIVATE ${bench_sources})
    target_include_directories(coopnav-${tool} PRIVATE ${PROJECT_SOURCE_DIR})
  endif()
  target_compile_definitions(coopnav-${tool} PRIVATE COOPNAV_DATA_DIR="${CMAKE_INSTALL_FULL_DATADIR}/coopnav"
                             COOPNAV_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
  install(TARGETS coopnav-${tool} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endforeach()

# Optional MPI for the experiment runner (Debian: libopenmpi-dev openmpi-bin). Without it the
# runner uses local worker processes only.
if(COOPNAV_MPI)
  find_package(MPI REQUIRED COMPONENTS CXX)
  target_link_libraries(coopnav-experiment PRIVATE MPI::MPI_CXX)
  target_compile_definitions(coopnav-experiment PRIVATE COOPNAV_MPI=1)
endif()
