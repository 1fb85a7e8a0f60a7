cmake_minimum_required(VERSION 3.20)
project(CellFlow VERSION 0.1.0 LANGUAGES C CXX) # C: FindHDF5 probes with a C compiler

# Release by default: the LB kernel is the hot loop.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CELLFLOW_NATIVE "Optimise for the build machine's CPU (-march=native)" ON)
option(CELLFLOW_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(CELLFLOW_TESTS "Build the C++ unit tests (GoogleTest)" ON)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

# The project runs on Debian's interpreter, which has numpy, h5py, pytest, ...
# (the python3 first on PATH may be a different one without them).
set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter (Debian's)")
set(PYTHON_EXECUTABLE ${Python_EXECUTABLE})
find_package(Python 3 REQUIRED COMPONENTS Interpreter Development.Module)
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 CONFIG REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(VTK 9 REQUIRED COMPONENTS CommonCore CommonDataModel IOXML)
find_package(HDF5 REQUIRED COMPONENTS C)

add_library(cellflow_warnings INTERFACE)
target_compile_options(cellflow_warnings INTERFACE -Wall -Wextra -Wpedantic
  # ISO mode (-std=c++17) would switch off FMA contraction, which the LB kernel relies on
  -ffp-contract=fast
  # nothing reads errno: without this, sqrt() is a call that keeps loops from vectorising
  -fno-math-errno)
if(CELLFLOW_NATIVE)
  target_compile_options(cellflow_warnings INTERFACE -march=native)
endif()
if(CELLFLOW_SANITIZE)
  target_compile_options(cellflow_warnings INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer)
  target_link_options(cellflow_warnings INTERFACE -fsanitize=address,undefined)
endif()

enable_testing()
add_subdirectory(core)
add_subdirectory(script_interface)
add_subdirectory(python)
add_subdirectory(testsuite)

# The launcher, like ESPResSo's pypresso: ./build/cellflow script.py
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/maintainer/cellflow.in ${CMAKE_BINARY_DIR}/cellflow @ONLY
               FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE
                                WORLD_READ WORLD_EXECUTE)
