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
