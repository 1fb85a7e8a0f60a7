#include "bindings.hpp"

#include "shapes/Shape.hpp"

#include <pybind11/eigen.h>
#include <pybind11/stl.h>

namespace py = pybind11;

namespace cellflow::bindings {

void bind_shapes(py::module_ &m) {
  using namespace cellflow::shapes;
  py::class_<Shape, std::shared_ptr<Shape>>(m, "Shape")
      .def("distance", &Shape::distance, py::arg("pos"))
      .def("is_inside", &Shape::is_inside, py::arg("pos"));
  py::class_<Wall, Shape, std::shared_ptr<Wall>>(m, "Wall").def(
      py::init<Vector3d const &, double>(), py::arg("normal"), py::arg("dist"));
  py::class_<Sphere, Shape, std::shared_ptr<Sphere>>(m, "Sphere")
      .def(py::init<Vector3d const &, double, int>(), py::arg("center"), py::arg("radius"),
           py::arg("direction"));
  py::class_<Cylinder, Shape, std::shared_ptr<Cylinder>>(m, "Cylinder")
      .def(py::init<Vector3d const &, Vector3d const &, double, double, int>(), py::arg("center"),
           py::arg("axis"), py::arg("radius"), py::arg("length"), py::arg("direction"));
  py::class_<Rhomboid, Shape, std::shared_ptr<Rhomboid>>(m, "Rhomboid")
      .def(py::init<Vector3d const &, Vector3d const &, Vector3d const &, Vector3d const &, int>(),
           py::arg("corner"), py::arg("a"), py::arg("b"), py::arg("c"), py::arg("direction"));
  py::class_<Union, Shape, std::shared_ptr<Union>>(m, "Union")
      .def(py::init([](std::vector<std::shared_ptr<Shape>> const &shapes) {
             return std::make_shared<Union>(
                 std::vector<std::shared_ptr<Shape const>>(shapes.begin(), shapes.end()));
           }),
           py::arg("shapes"));
  py::class_<Inverted, Shape, std::shared_ptr<Inverted>>(m, "Inverted")
      .def(py::init([](std::shared_ptr<Shape> const &shape) {
             return std::make_shared<Inverted>(shape);
           }),
           py::arg("shape"));
}

} // namespace cellflow::bindings
