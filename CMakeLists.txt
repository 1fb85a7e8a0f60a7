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
# The core is a static library inside one extension module: with hidden symbols
# its calls are not interposable, so the compiler may inline them (a call like
# LBFluid::slot() otherwise goes through the PLT in the coupling's hot loops).
set(CMAKE_CXX_VISIBILITY_PRESET hidden)
set(CMAKE_VISIBILITY_INLINES_HIDDEN ON)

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
find_package(MPI REQUIRED COMPONENTS CXX) # Debian's Open MPI

add_library(cellflow_warnings INTERFACE)
target_compile_options(cellflow_warnings INTERFACE -Wall -Wextra -Wpedantic
  # ISO mode (-std=c++17) would switch off FMA contraction, which the LB kernel relies on
  -ffp-contract=fast
  # nothing reads errno: without this, sqrt() is a call that keeps loops from vectorising
  -fno-math-errno
  # nothing reads the floating-point exception flags (NaN and inf are checked as
  # values): GCC may then compute arithmetic whose result a select drops, which
  # the membrane loops need to vectorise. It changes no value; clang's default.
  -fno-trapping-math)
if(CELLFLOW_NATIVE)
  target_compile_options(cellflow_warnings INTERFACE -march=native)
endif()
if(CELLFLOW_SANITIZE)
  # every report is an error (UBSan would print and go on)
  target_compile_options(cellflow_warnings INTERFACE -fsanitize=address,undefined
                         -fno-sanitize-recover=all -fno-omit-frame-pointer)
  target_link_options(cellflow_warnings INTERFACE -fsanitize=address,undefined)
endif()

# a micro-benchmark of the population layout (maintainer/benchmarks/lattice_layout.cpp);
# built only on request
add_executable(lattice_layout_benchmark EXCLUDE_FROM_ALL maintainer/benchmarks/lattice_layout.cpp)
target_link_libraries(lattice_layout_benchmark PRIVATE cellflow_warnings)

enable_testing()
add_subdirectory(core)
add_subdirectory(script_interface)
add_subdirectory(python)
add_subdirectory(testsuite)
add_subdirectory(doc)

# The launcher, like ESPResSo's pypresso: ./build/cellflow script.py runs the
# build tree; the installed bin/cellflow finds the installed package relative
# to itself (so a relocated or extracted package works too).
set(CELLFLOW_LAUNCHER_PYTHONPATH "${CMAKE_BINARY_DIR}/python")
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/maintainer/cellflow.in ${CMAKE_BINARY_DIR}/cellflow @ONLY
               FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE
                                WORLD_READ WORLD_EXECUTE)

# Installation (GNU layout): the Python package with its extension where
# Debian's /usr/bin/python3 finds it for the prefix (/usr:
# lib/python3/dist-packages, /usr/local and others: lib/python3.X/dist-packages),
# the launcher in bin/, the samples and the documentation in share/.
set(CMAKE_INSTALL_DOCDIR "share/doc/cellflow" CACHE PATH "Documentation (Debian: share/doc/<package>)")
include(GNUInstallDirs)
set(CELLFLOW_INSTALL_PYTHONDIR "" CACHE STRING
    "Where the cellflow package is installed, relative to the prefix (empty: Debian's place for it)")
set(CELLFLOW_PYTHONDIR "${CELLFLOW_INSTALL_PYTHONDIR}")
if(NOT CELLFLOW_PYTHONDIR AND CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(CELLFLOW_PYTHONDIR "lib/python3/dist-packages")
elseif(NOT CELLFLOW_PYTHONDIR)
  set(CELLFLOW_PYTHONDIR "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages")
endif()
file(RELATIVE_PATH CELLFLOW_LAUNCHER_RELPATH "${CMAKE_INSTALL_FULL_BINDIR}"
     "${CMAKE_INSTALL_PREFIX}/${CELLFLOW_PYTHONDIR}")
set(CELLFLOW_LAUNCHER_PYTHONPATH "$(dirname \"$(readlink -f \"$0\")\")/${CELLFLOW_LAUNCHER_RELPATH}")
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/maintainer/cellflow.in
               ${CMAKE_BINARY_DIR}/install/cellflow @ONLY)
install(PROGRAMS ${CMAKE_BINARY_DIR}/install/cellflow DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/python/cellflow
        DESTINATION ${CELLFLOW_PYTHONDIR} FILES_MATCHING PATTERN "*.py")
install(TARGETS _cellflow LIBRARY DESTINATION ${CELLFLOW_PYTHONDIR}/cellflow)
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/samples/
        DESTINATION ${CMAKE_INSTALL_DATADIR}/cellflow/samples FILES_MATCHING PATTERN "*.py")
install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/doc/ DESTINATION ${CMAKE_INSTALL_DOCDIR}
        FILES_MATCHING PATTERN "*.md" PATTERN "*.png" PATTERN "*.dat" PATTERN "*.ipynb"
        PATTERN "sphinx" EXCLUDE)
# the HTML guide, if `cmake --build build --target doc` built it
install(DIRECTORY ${CMAKE_BINARY_DIR}/doc/html DESTINATION ${CMAKE_INSTALL_DOCDIR} OPTIONAL)

# A Debian package of the installed tree: `cpack -G DEB` in the build folder
# (maintainer/build-deb.sh configures a portable /usr build for it). The
# library dependencies come from dpkg-shlibdeps, the Python modules are named.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME cellflow)
set(CPACK_PACKAGE_VENDOR "CellFlow developers")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "Deformable cells in lattice-Boltzmann flow (object-in-fluid membranes, friction coupling)")
set(CPACK_PACKAGE_CONTACT "CellFlow developers <cellflow@localhost>")
set(CPACK_PACKAGING_INSTALL_PREFIX "${CMAKE_INSTALL_PREFIX}")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# the extension module is built for this interpreter's minor version
math(EXPR CELLFLOW_PYTHON_NEXT_MINOR "${Python_VERSION_MINOR} + 1")
set(CPACK_DEBIAN_PACKAGE_DEPENDS
    "python3 (>= ${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}), python3 (<< ${Python_VERSION_MAJOR}.${CELLFLOW_PYTHON_NEXT_MINOR}), python3-numpy, python3-scipy, python3-h5py")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "python3-matplotlib, python3-vtk9")
include(CPack)
