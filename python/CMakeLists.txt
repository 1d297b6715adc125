# The Python package (docs/python.md): the pybind11 module coopnav._coopnav over the same static
# library, and the pure-Python parts of python/coopnav/. Built when COOPNAV_PYTHON is ON, or AUTO
# (the default) and Debian's python3-pybind11 and python3-numpy are importable by the interpreter.
include(${PROJECT_SOURCE_DIR}/cmake/CoopnavFlags.cmake)

# Debian's packages belong to Debian's interpreter; another python3 first on PATH (pyenv, a venv)
# would not see them. -DPython3_EXECUTABLE=... chooses another one.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
set(coopnav_python_found OFF)
if(Python3_FOUND)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import numpy, pybind11; print(pybind11.get_cmake_dir(), end='')"
                  OUTPUT_VARIABLE coopnav_pybind11_dir RESULT_VARIABLE coopnav_python_probe ERROR_QUIET)
  if(coopnav_python_probe EQUAL 0)
    set(coopnav_python_found ON)
  endif()
endif()
if(COOPNAV_PYTHON STREQUAL "AUTO")
  set(coopnav_python_on ${coopnav_python_found})
elseif(COOPNAV_PYTHON)
  if(NOT coopnav_python_found)
    message(FATAL_ERROR "COOPNAV_PYTHON=ON needs python3-pybind11 and python3-numpy for ${Python3_EXECUTABLE}")
  endif()
  set(coopnav_python_on ON)
else()
  set(coopnav_python_on OFF)
endif()
set(COOPNAV_PYTHON_BUILT ${coopnav_python_on} PARENT_SCOPE)
if(NOT coopnav_python_on)
  message(STATUS "coopnav Python package: off (COOPNAV_PYTHON=${COOPNAV_PYTHON}; needs python3-pybind11 and python3-numpy)")
  return()
endif()
message(STATUS "coopnav Python package: on (${Python3_EXECUTABLE})")
set(COOPNAV_PYTHON_EXECUTABLE ${Python3_EXECUTABLE} PARENT_SCOPE)

set(pybind11_DIR ${coopnav_pybind11_dir})
find_package(pybind11 CONFIG REQUIRED)

# The package as it is imported, in the build tree: PYTHONPATH=build/python (what the tests use).
set(package_dir ${CMAKE_CURRENT_BINARY_DIR}/coopnav)
pybind11_add_module(_coopnav MODULE src/coopnav_module.cpp)
coopnav_target_flags(_coopnav)
# Public headers only (libcoopnav/include): the binding marshals arrays over the library's API.
target_link_libraries(_coopnav PRIVATE coopnav)
set_target_properties(_coopnav PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${package_dir})
file(GLOB python_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/coopnav/*.py)
foreach(src IN LISTS python_sources)
  get_filename_component(name ${src} NAME)
  configure_file(${src} ${package_dir}/${name} COPYONLY)
endforeach()

# cmake --install build puts the package where Debian's python3 finds it: PREFIX/lib/python3.X/
# dist-packages (/usr/local/lib/python3.11/dist-packages for the default prefix).
set(COOPNAV_PYTHON_INSTALL_DIR "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages"
    CACHE STRING "Where cmake --install puts the coopnav Python package, relative to the prefix")
install(TARGETS _coopnav LIBRARY DESTINATION ${COOPNAV_PYTHON_INSTALL_DIR}/coopnav COMPONENT python)
install(FILES ${python_sources} DESTINATION ${COOPNAV_PYTHON_INSTALL_DIR}/coopnav COMPONENT python)

# A C++ NavEnv trace for the bit-for-bit test (test/python/test_parallel_env.py).
if(COOPNAV_BUILD_TESTS)
  add_executable(coopnav_navenv_trace ${PROJECT_SOURCE_DIR}/test/python/navenv_trace.cpp)
  coopnav_target_flags(coopnav_navenv_trace)
  target_link_libraries(coopnav_navenv_trace PRIVATE coopnav)
endif()
