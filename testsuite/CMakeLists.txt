# Under CELLFLOW_SANITIZE the extension module carries ASan and UBSan: the
# interpreter is not instrumented, so the ASan runtime is preloaded, leak
# detection is off (the interpreter's own allocations at exit) and any report
# ends the process with an error.
set(CELLFLOW_TEST_ENV_EXTRA)
if(CELLFLOW_SANITIZE)
  # libstdc++ too: ASan wraps __cxa_throw and must find the real one when it
  # starts (the interpreter itself does not load libstdc++)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so
                  OUTPUT_VARIABLE CELLFLOW_LIBASAN OUTPUT_STRIP_TRAILING_WHITESPACE)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libstdc++.so
                  OUTPUT_VARIABLE CELLFLOW_LIBSTDCXX OUTPUT_STRIP_TRAILING_WHITESPACE)
  foreach(lib CELLFLOW_LIBASAN CELLFLOW_LIBSTDCXX)
    if(NOT IS_ABSOLUTE "${${lib}}" OR NOT EXISTS "${${lib}}")
      message(FATAL_ERROR "CELLFLOW_SANITIZE: ${CMAKE_CXX_COMPILER} does not name its runtime "
                          "library (${lib} = '${${lib}}'); the tests could not preload it")
    endif()
  endforeach()
  set(CELLFLOW_TEST_ENV_EXTRA
      "LD_PRELOAD=${CELLFLOW_LIBASAN} ${CELLFLOW_LIBSTDCXX}"
      # HDF5 asks malloc for absurd sizes when it reads a damaged file and
      # handles the NULL; ASan would abort instead
      "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1:allocator_may_return_null=1"
      "UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1"
      # the interpreter's allocations go through ASan too (10-50x slower):
      # a tenth of the fuzz cases
      "CELLFLOW_FUZZ_SCALE=0.1")
endif()
set(CELLFLOW_PYTHON_TEST_ENV "PYTHONPATH=${CMAKE_BINARY_DIR}/python"
    "CELLFLOW_SOURCE_DIR=${CMAKE_SOURCE_DIR}" ${CELLFLOW_TEST_ENV_EXTRA})

# Python tests: one ctest entry per file so that `ctest -j2` spreads them.
file(GLOB CELLFLOW_PYTHON_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/test_*.py
     ${CMAKE_CURRENT_SOURCE_DIR}/samples/test_*.py)
foreach(test ${CELLFLOW_PYTHON_TESTS})
  get_filename_component(name ${test} NAME_WE)
  add_test(NAME python_${name}
           COMMAND ${Python_EXECUTABLE} -m pytest -q -rs -p no:cacheprovider ${test})
  set_tests_properties(python_${name} PROPERTIES
    ENVIRONMENT "${CELLFLOW_PYTHON_TEST_ENV};OMP_NUM_THREADS=1"
    LABELS python)
endforeach()

# The threaded cell side: the coupling, membrane and restart tests again on two
# OpenMP threads (the same physics and tolerances; test_parallel.py checks that
# the results are bit-identical). PROCESSORS 2 keeps ctest -j2 from running
# another test beside them.
foreach(name test_lb_coupling test_oif_cell test_io_checkpoint test_particles)
  add_test(NAME python_${name}_2threads
           COMMAND ${Python_EXECUTABLE} -m pytest -q -rs -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/python/${name}.py)
  set_tests_properties(python_${name}_2threads PROPERTIES
    ENVIRONMENT "${CELLFLOW_PYTHON_TEST_ENV};OMP_NUM_THREADS=2"
    PROCESSORS 2 LABELS python)
endforeach()

# ESPResSo 4.2 scripts, run unchanged through the compatibility layer
# (`cellflow --espresso`), each in its own working directory. Exit code 77:
# skipped (../shared/meshes absent).
file(GLOB CELLFLOW_ESPRESSO_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/espresso/*.py)
foreach(test ${CELLFLOW_ESPRESSO_TESTS})
  get_filename_component(name ${test} NAME_WE)
  set(dir ${CMAKE_CURRENT_BINARY_DIR}/espresso_${name})
  file(MAKE_DIRECTORY ${dir})
  add_test(NAME espresso_${name} COMMAND ${CMAKE_BINARY_DIR}/cellflow --espresso ${test}
           WORKING_DIRECTORY ${dir})
  set_tests_properties(espresso_${name} PROPERTIES
    ENVIRONMENT "OMP_NUM_THREADS=1;CELLFLOW_SOURCE_DIR=${CMAKE_SOURCE_DIR}"
    SKIP_RETURN_CODE 77 LABELS espresso)
endforeach()

# `cmake --install` into a temporary prefix, and a sample run from there.
add_test(NAME install_prefix
         COMMAND ${Python_EXECUTABLE} -m pytest -q -rs -p no:cacheprovider
                 ${CMAKE_CURRENT_SOURCE_DIR}/install/test_install.py)
set_tests_properties(install_prefix PROPERTIES
  ENVIRONMENT "CELLFLOW_BUILD_DIR=${CMAKE_BINARY_DIR};CELLFLOW_SOURCE_DIR=${CMAKE_SOURCE_DIR}"
  LABELS install)
