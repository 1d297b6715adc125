# Tests that drive installed packages and command-line tools.
# COST (seconds in a ctest -j2 run): in a fresh build directory, without timings from an earlier
# run, ctest would start these longest tests last, and one would run alone at the end.
# A sanitizer build's static library cannot be linked by an uninstrumented consumer.
if(NOT COOPNAV_SANITIZE)
  add_test(NAME consumer:find_package_build COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/consumer_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  set_tests_properties(consumer:find_package_build PROPERTIES COST 8)
endif()
if(COOPNAV_BUILD_APPS)
  add_test(NAME cli:contract COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh ${PROJECT_BINARY_DIR}/apps ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli:contract PROPERTIES COST 26)
endif()
if(COOPNAV_BUILD_APPS)
  # SIGKILL at random moments, then --resume (5 kills here; docs/reliability.md runs 100+).
  add_test(NAME cli:kill_resume COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/kill_resume.sh ${PROJECT_BINARY_DIR}/apps ${PROJECT_SOURCE_DIR} 5)
  set_tests_properties(cli:kill_resume PROPERTIES TIMEOUT 600 COST 29)
endif()
if(COOPNAV_BUILD_APPS)
  # The experiment runner on data/experiments/smoke.json: bad plans, a full run, resume of a
  # half-finished cell, aggregation alone (experiment_cli_test.sh).
  add_test(NAME cli:experiment_smoke COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/experiment_cli_test.sh ${PROJECT_BINARY_DIR}/apps ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli:experiment_smoke PROPERTIES TIMEOUT 600 COST 11)
  if(COOPNAV_MPI)
    add_test(NAME cli:experiment_mpi COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/experiment_mpi_test.sh ${PROJECT_BINARY_DIR}/apps ${PROJECT_SOURCE_DIR} ${MPIEXEC_EXECUTABLE})
    set_tests_properties(cli:experiment_mpi PROPERTIES TIMEOUT 600)
  endif()
  # Two processes per thread count with the same seed write identical per-update parameter traces.
  add_test(NAME cli:determinism_trace COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/determinism_trace.sh ${PROJECT_BINARY_DIR}/apps ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli:determinism_trace PROPERTIES COST 4)
endif()
if(COOPNAV_BUILD_APPS)
  # The replay page of a short rollout in headless Chromium: two screenshots, the page's data
  # attributes, no console messages. Skipped (exit 77) with the reason when Chromium is absent.
  add_test(NAME cli:replay_browser COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/replay_browser_test.py ${PROJECT_BINARY_DIR}/apps ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli:replay_browser PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77 COST 21)
endif()
if(COOPNAV_PYTHON_BUILT)
  # The Python package's pytest suite (test/python; docs/python.md): the parallel-API rules, bit
  # equality with NavEnv, VecEnv, the shipped team against coopnav-eval, the PyTorch actor
  # (skipped with the reason without torch), bad input.
  add_test(NAME python:pytest COMMAND ${COOPNAV_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python:pytest PROPERTIES TIMEOUT 300 COST 31 ENVIRONMENT
    "PYTHONPATH=${PROJECT_BINARY_DIR}/python;COOPNAV_BUILD_DIR=${PROJECT_BINARY_DIR};COOPNAV_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endif()
