#include "bindings.hpp"

#include "System.hpp"
#include "utils/stream_triad.hpp"

#include <omp.h>

#include <pybind11/eigen.h>

namespace py = pybind11;

namespace cellflow::bindings {

void bind_system(py::module_ &m) {
  py::class_<System, std::shared_ptr<System>> system(m, "System");
  system.def(py::init<Vector3d const &, double>(), py::arg("box_l"), py::arg("time_step"))
      .def_property_readonly("box_l", &System::box_l)
      .def_property("time_step", &System::time_step, &System::set_time_step)
      .def_property_readonly("time", &System::time)
      .def_property_readonly("steps", &System::steps)
      .def_property("lb", &System::lb, &System::set_lb)
      .def("integrate", &System::integrate, py::arg("steps"),
           py::call_guard<py::gil_scoped_release>());
  bind_particles(m, system);
  bind_oif(m, system);
  m.def("stream_triad_bandwidth", &utils::stream_triad_bandwidth, py::arg("n"), py::arg("repeats"),
        py::call_guard<py::gil_scoped_release>(),
        "Memory bandwidth in bytes/s of a STREAM triad (for the benchmarks)");
  m.def("stream_update_bandwidth", &utils::stream_update_bandwidth, py::arg("n"),
        py::arg("repeats"), "In-place update bandwidth (bytes/s, 16 per element)");
  m.def("omp_max_threads", [] { return omp_get_max_threads(); });
}

} // namespace cellflow::bindings
