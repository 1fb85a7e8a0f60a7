find_package(GTest REQUIRED)
add_executable(core_tests test_shapes.cpp test_lb.cpp test_mesh.cpp test_membrane.cpp test_math.cpp)
target_link_libraries(core_tests PRIVATE cellflow_core GTest::gtest_main cellflow_warnings)
include(GoogleTest)
gtest_discover_tests(core_tests PROPERTIES LABELS cpp ENVIRONMENT OMP_NUM_THREADS=1)
# the membrane, mesh and fluid unit tests again on two threads
add_test(NAME core_tests_2threads COMMAND core_tests)
set_tests_properties(core_tests_2threads PROPERTIES ENVIRONMENT OMP_NUM_THREADS=2 PROCESSORS 2
                     LABELS cpp)
