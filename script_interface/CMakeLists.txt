pybind11_add_module(_cellflow MODULE NO_EXTRAS io.cpp module.cpp lb.cpp oif.cpp particles.cpp shapes.cpp system.cpp)
target_link_libraries(_cellflow PRIVATE cellflow_core cellflow_io cellflow_warnings)
set_target_properties(_cellflow PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/cellflow)
# GCC 12 reports false maybe-uninitialized warnings inside pybind11's Eigen casters.
target_compile_options(_cellflow PRIVATE -Wno-maybe-uninitialized)
# Every library it needs has its soname in the system's library path (HDF5's
# libhdf5_serial.so.103 included): no RPATH in the build or the install tree.
set_target_properties(_cellflow PROPERTIES SKIP_BUILD_RPATH ON)
