add_library(cellflow_core STATIC
  System.cpp
  bonded_interactions/OifGlobalForces.cpp
  bonded_interactions/OifLocalForces.cpp
  communication/Communicator.cpp
  coupling/LBCoupling.cpp
  integrators/Langevin.cpp
  lb/LBFluid.cpp
  lb/LBParameters.cpp
  nonbonded_interactions/MembraneContact.cpp
  nonbonded_interactions/NonBonded.cpp
  oif/Mesh.cpp
  particles/Decomposition.cpp
  particles/Particles.cpp
  shapes/Shape.cpp
  utils/stream_triad.cpp
)
target_include_directories(cellflow_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cellflow_core PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX PRIVATE cellflow_warnings)
# MPI is linked, but its headers stay in communication/Communicator.cpp
target_link_libraries(cellflow_core PRIVATE MPI::MPI_CXX)

# VTK and HDF5 are heavy: their own target, nothing else sees their headers.
add_library(cellflow_io STATIC io/vtk.cpp io/h5md.cpp)
target_link_libraries(cellflow_io PUBLIC cellflow_core PRIVATE ${VTK_LIBRARIES} HDF5::HDF5
                      cellflow_warnings)

if(CELLFLOW_TESTS)
  add_subdirectory(tests)
endif()
