# Python tests: one ctest entry per file so that `ctest -j2` spreads them.
file(GLOB CELLFLOW_PYTHON_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/test_*.py
     ${CMAKE_CURRENT_SOURCE_DIR}/samples/test_*.py)
foreach(test ${CELLFLOW_PYTHON_TESTS})
  get_filename_component(name ${test} NAME_WE)
  add_test(NAME python_${name}
           COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${test})
  set_tests_properties(python_${name} PROPERTIES
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;OMP_NUM_THREADS=1;CELLFLOW_SOURCE_DIR=${CMAKE_SOURCE_DIR}"
    LABELS python)
endforeach()

# The threaded cell side: the coupling, membrane and restart tests again on two
# OpenMP threads (the same physics and tolerances; test_parallel.py checks that
# the results are bit-identical). PROCESSORS 2 keeps ctest -j2 from running
# another test beside them.
foreach(name test_lb_coupling test_oif_cell test_io_checkpoint test_particles)
  add_test(NAME python_${name}_2threads
           COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/python/${name}.py)
  set_tests_properties(python_${name}_2threads PROPERTIES
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;OMP_NUM_THREADS=2;CELLFLOW_SOURCE_DIR=${CMAKE_SOURCE_DIR}"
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
         COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider
                 ${CMAKE_CURRENT_SOURCE_DIR}/install/test_install.py)
set_tests_properties(install_prefix PROPERTIES
  ENVIRONMENT "CELLFLOW_BUILD_DIR=${CMAKE_BINARY_DIR};CELLFLOW_SOURCE_DIR=${CMAKE_SOURCE_DIR}"
  LABELS install)
