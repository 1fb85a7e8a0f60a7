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
