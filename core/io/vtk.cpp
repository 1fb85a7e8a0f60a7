#include "io/vtk.hpp"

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

  vtkIdType id = 0; // VTK's point order: x fastest
  for (int z = 0; z < n[2]; ++z)
    for (int y = 0; y < n[1]; ++y)
      for (int x = 0; x < n[0]; ++x, ++id) {
        Vector3i const node(x, y, z);
        Vector3d const u = fluid.node_velocity(node);
        velocity->SetTuple3(id, u[0], u[1], u[2]);
        density->SetValue(id, fluid.node_density(node));
        boundary->SetValue(id, fluid.node_boundary(node) + 1);
      }
  image->GetPointData()->AddArray(velocity);
  image->GetPointData()->AddArray(density);
  image->GetPointData()->AddArray(boundary);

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

} // namespace cellflow::io
