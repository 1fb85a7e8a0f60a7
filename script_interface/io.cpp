// Trajectory output (H5MD through HDF5).
#include "bindings.hpp"

#include "System.hpp"
#include "io/h5md.hpp"

namespace py = pybind11;

namespace cellflow::bindings {

void bind_io(py::module_ &m) {
  py::class_<io::H5mdWriter>(m, "H5mdWriter")
      .def(py::init<std::string const &, System const &, bool, bool>(), py::arg("path"),
           py::arg("system"), py::arg("append"), py::arg("overwrite"))
      .def("write", &io::H5mdWriter::write, py::arg("system"))
      .def_property_readonly("frames", &io::H5mdWriter::frames)
      .def_property_readonly("path", &io::H5mdWriter::path)
      .def("close", &io::H5mdWriter::close);
}

} // namespace cellflow::bindings
