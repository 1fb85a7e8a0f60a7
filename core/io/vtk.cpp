#include "io/vtk.hpp"

#include "communication/Communicator.hpp"
#include "lb/LBFluid.hpp"

#include <vtkDoubleArray.h>
#include <vtkImageData.h>
#include <vtkIntArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkXMLImageDataWriter.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace cellflow::io {

namespace {

/// Writes @p image to @p path through a temporary file (an existing file is
/// replaced only by a complete one).
void write_image(vtkImageData *image, std::string const &path) {
  std::string const tmp = path + ".tmp";
  if (!std::ofstream(tmp)) // report an unwritable path ourselves, before VTK logs it
    throw std::runtime_error("write_vtk: cannot write '" + path + "' (" + std::strerror(errno) +
                             ")");
  vtkNew<vtkXMLImageDataWriter> writer;
  writer->SetFileName(tmp.c_str());
  writer->SetInputData(image);
  writer->SetDataModeToAppended();
  writer->EncodeAppendedDataOff();
  if (writer->Write() != 1 || writer->GetErrorCode() != 0) {
    std::remove(tmp.c_str());
    throw std::runtime_error("write_vtk: cannot write '" + path + "'");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw std::runtime_error("write_vtk: cannot rename the temporary file to '" + path + "'");
  }
}

} // namespace

void write_lb_vtk(lb::LBFluid const &fluid, std::string const &path) {
  Vector3i const n = fluid.shape();
  double const agrid = fluid.params().agrid;
  vtkNew<vtkImageData> image;
  image->SetDimensions(n[0], n[1], n[2]);
  image->SetSpacing(agrid, agrid, agrid);
  image->SetOrigin(0.5 * agrid, 0.5 * agrid, 0.5 * agrid);

  vtkNew<vtkDoubleArray> velocity;
  velocity->SetName("velocity");
  velocity->SetNumberOfComponents(3);
  velocity->SetNumberOfTuples(static_cast<vtkIdType>(n[0]) * n[1] * n[2]);
  vtkNew<vtkDoubleArray> density;
  density->SetName("density");
  density->SetNumberOfTuples(velocity->GetNumberOfTuples());
  vtkNew<vtkIntArray> boundary;
  boundary->SetName("boundary");
  boundary->SetNumberOfTuples(velocity->GetNumberOfTuples());

  // every node from the rank that owns it (the others add zeros: exact);
  // rank 0 writes, and its error, if any, is raised on every rank
  vtkIdType id = 0; // VTK's point order: x fastest
  for (int z = 0; z < n[2]; ++z)
    for (int y = 0; y < n[1]; ++y)
      for (int x = 0; x < n[0]; ++x, ++id) {
        Vector3i const node(x, y, z);
        bool const mine = fluid.owns(node);
        Vector3d const u = mine ? fluid.node_velocity(node) : Vector3d::Zero();
        velocity->SetTuple3(id, u[0], u[1], u[2]);
        density->SetValue(id, mine ? fluid.node_density(node) : 0.);
        boundary->SetValue(id, fluid.node_boundary(node) + 1);
      }
  auto const &comm = communication::Communicator::world();
  auto const count = static_cast<std::size_t>(velocity->GetNumberOfTuples());
  comm.sum(velocity->GetPointer(0), 3 * count);
  comm.sum(density->GetPointer(0), count);
  image->GetPointData()->AddArray(velocity);
  image->GetPointData()->AddArray(density);
  image->GetPointData()->AddArray(boundary);
  std::string error;
  if (comm.rank() == 0) {
    try {
      write_image(image, path);
    } catch (std::exception const &e) {
      error = e.what();
    }
  }
  error = comm.broadcast(error, 0);
  if (!error.empty())
    throw std::runtime_error(error);
}

} // namespace cellflow::io
