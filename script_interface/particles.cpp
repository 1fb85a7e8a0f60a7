// Particles, thermostat and short-range repulsion of a System.
#include "bindings.hpp"

#include "System.hpp"
#include "shapes/Shape.hpp"

#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <map>
#include <optional>
#include <utility>
#include <vector>

namespace py = pybind11;

namespace cellflow::bindings {

namespace {
using Rows3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using Ids = std::vector<int>;

/// A soft-sphere law as a dict (None when not set).
py::object soft_sphere_dict(std::optional<nonbonded::SoftSphere> const &ia) {
  if (!ia)
    return py::none();
  return py::dict(py::arg("a") = ia->a, py::arg("n") = ia->n, py::arg("cutoff") = ia->cutoff,
                  py::arg("offset") = ia->offset);
}

/// (type1, type2, a, n, cutoff, offset) per pair of types.
std::vector<py::tuple>
soft_sphere_rows(std::map<std::pair<int, int>, nonbonded::SoftSphere> const &pairs) {
  std::vector<py::tuple> out;
  for (auto const &[types, ia] : pairs)
    out.push_back(py::make_tuple(types.first, types.second, ia.a, ia.n, ia.cutoff, ia.offset));
  return out;
}

void check_ids(System const &s, Ids const &ids) {
  for (int id : ids)
    s.particles().check_id(id, "id");
}

void check_rows(Ids const &ids, Eigen::Index rows, char const *name) {
  if (rows != static_cast<Eigen::Index>(ids.size()))
    throw std::invalid_argument(std::string("Particles: '") + name +
                                "' must have one row per particle (" + std::to_string(ids.size()) +
                                "), got " + std::to_string(rows));
}

/// Getter and setter of a per-particle 3-vector field.
template <std::vector<Vector3d> Particles::*Field>
void def_vector_field(py::class_<System, std::shared_ptr<System>> &c, char const *name,
                      bool writable = true) {
  c.def((std::string("get_") + name).c_str(), [](System const &s, Ids const &ids) {
    check_ids(s, ids);
    Rows3 out(ids.size(), 3);
    for (std::size_t k = 0; k < ids.size(); ++k)
      out.row(k) = (s.particles().*Field)[ids[k]].transpose();
    return out;
  });
  if (!writable)
    return;
  c.def((std::string("set_") + name).c_str(), [name](System &s, Ids const &ids, Rows3 const &v) {
    check_ids(s, ids);
    check_rows(ids, v.rows(), name);
    if (!v.allFinite())
      throw std::invalid_argument(std::string("Particles: '") + name + "' must be finite");
    // (the stability check depends on the positions, not the velocities or forces)
    auto &p = s.particles_mut(Field == &Particles::pos);
    for (std::size_t k = 0; k < ids.size(); ++k)
      (p.*Field)[ids[k]] = v.row(k).transpose();
  });
}
} // namespace

void bind_particles(py::module_ &m, py::class_<System, std::shared_ptr<System>> &c) {
  m.def(
      "coupling_min_stable_mass",
      [](double xi, double dt, double fluid_mass, std::string const &scheme, double limit) {
        return coupling::LBCoupling::min_stable_mass(xi, dt, fluid_mass,
                                                     coupling::scheme_from_string(scheme), limit);
      },
      py::arg("xi"), py::arg("time_step"), py::arg("fluid_mass"), py::arg("scheme"),
      py::arg("limit"));
  c.def("clear_particles", &System::clear_particles);
  c.def("check_explicit_stability", &System::check_explicit_stability);
  c.def_property_readonly("n_particles", [](System const &s) { return s.particles().size(); })
      .def(
          "add_particles",
          [](System &s, Rows3 const &pos, Rows3 const &vel, std::vector<double> const &mass,
             std::vector<int> const &type) {
            auto const n = static_cast<std::size_t>(pos.rows());
            if (vel.rows() != pos.rows() || mass.size() != n || type.size() != n)
              throw std::invalid_argument(
                  "Particles: pos, v, mass and type need one entry per particle");
            for (std::size_t k = 0; k < n; ++k) // all or nothing
              Particles::validate(pos.row(k).transpose(), vel.row(k).transpose(), mass[k], type[k]);
            auto &p = s.particles_mut();
            int const first = p.size();
            for (std::size_t k = 0; k < n; ++k)
              p.add(pos.row(k).transpose(), vel.row(k).transpose(), mass[k], type[k]);
            return first;
          },
          py::arg("pos"), py::arg("v"), py::arg("mass"), py::arg("type"))
      .def("get_mass",
           [](System const &s, Ids const &ids) {
             check_ids(s, ids);
             Eigen::VectorXd out(ids.size()); // a numpy array, not a list of floats
             for (std::size_t k = 0; k < ids.size(); ++k)
               out[k] = s.particles().mass[ids[k]];
             return out;
           })
      .def("set_mass",
           [](System &s, Ids const &ids, std::vector<double> const &mass) {
             check_ids(s, ids);
             check_rows(ids, static_cast<Eigen::Index>(mass.size()), "mass");
             for (double value : mass)
               require(std::isfinite(value) && value > 0., "Particles", "mass", "> 0", value);
             auto &p = s.particles_mut();
             for (std::size_t k = 0; k < ids.size(); ++k)
               p.mass[ids[k]] = mass[k];
           })
      .def("get_int",
           [](System const &s, Ids const &ids, std::string const &what) {
             check_ids(s, ids);
             auto const &p = s.particles();
             if (what != "type" && what != "cell" && what != "fix")
               throw std::invalid_argument("Particles: no integer property '" + what + "'");
             Eigen::VectorXi out(ids.size()); // a numpy array, not a list of ints
             for (std::size_t k = 0; k < ids.size(); ++k) {
               int const id = ids[k];
               out[k] = what == "type" ? p.type[id] : what == "cell" ? p.cell[id] : p.fix[id];
             }
             return out;
           })
      .def("set_type",
           [](System &s, Ids const &ids, std::vector<int> const &type) {
             check_ids(s, ids);
             check_rows(ids, static_cast<Eigen::Index>(type.size()), "type");
             for (int t : type)
               require(t >= 0, "Particles", "type", ">= 0", t);
             auto &p = s.particles_mut();
             for (std::size_t k = 0; k < ids.size(); ++k)
               p.type[ids[k]] = type[k];
           })
      .def("set_fix",
           [](System &s, Ids const &ids, std::vector<int> const &fix) {
             check_ids(s, ids);
             check_rows(ids, static_cast<Eigen::Index>(fix.size()), "fix");
             auto &p = s.particles_mut(false);
             for (std::size_t k = 0; k < ids.size(); ++k)
               p.fix[ids[k]] = static_cast<std::uint8_t>(fix[k] & 7);
           })
      .def("set_langevin", [](System &s, double kT, double gamma,
                              std::uint64_t seed) { s.set_langevin(Langevin(kT, gamma, seed)); })
      .def("clear_langevin", [](System &s) { s.set_langevin(std::nullopt); })
      .def("set_lb_coupling",
           [](System &s, double gamma, std::string const &scheme) {
             coupling::LBCoupling c(gamma, coupling::scheme_from_string(scheme));
             if (s.lb_coupling())
               for (auto const &[type, g] : s.lb_coupling()->type_gammas())
                 c.set_type_gamma(type, g);
             s.set_lb_coupling(c);
           })
      .def("set_lb_type_gamma",
           [](System &s, int type, double gamma) {
             if (!s.lb_coupling())
               throw std::invalid_argument(
                   "LB coupling: call thermostat.set_lb(LB_fluid=, gamma=) first");
             auto c = *s.lb_coupling();
             c.set_type_gamma(type, gamma);
             s.set_lb_coupling(c);
           })
      .def("lb_gamma_of",
           [](System const &s, int type) {
             return s.lb_coupling() ? s.lb_coupling()->gamma_of(type) : 0.;
           })
      .def("clear_lb_coupling", [](System &s) { s.set_lb_coupling(std::nullopt); })
      .def("set_soft_sphere",
           [](System &s, int t1, int t2, double a, double n, double cutoff, double offset) {
             s.set_soft_sphere(t1, t2, nonbonded::SoftSphere(a, n, cutoff, offset));
           })
      .def("get_soft_sphere",
           [](System const &s, int t1, int t2) {
             return soft_sphere_dict(s.nonbonded().soft_sphere(t1, t2));
           })
      .def("set_membrane_contact",
           [](System &s, int t1, int t2, double a, double n, double cutoff, double offset) {
             s.set_membrane_contact(t1, t2, nonbonded::SoftSphere(a, n, cutoff, offset));
           })
      .def("get_membrane_contact",
           [](System const &s, int t1, int t2) {
             return soft_sphere_dict(s.membrane_contacts().get(t1, t2));
           })
      .def("membrane_contact_pairs",
           [](System const &s) { return soft_sphere_rows(s.membrane_contacts().pairs()); })
      .def("membrane_contact_energy",
           [](System const &s) {
             return s.membrane_contacts().energy(s.particles(), s.cells(), s.box_l());
           })
      .def("set_skin", &System::set_skin)
      .def("skin", [](System const &s) { return s.nonbonded().skin(); })
      .def("pair_list_builds", [](System const &s) { return s.nonbonded().pair_list_builds(); })
      .def("contact_searches", [](System const &s) { return s.membrane_contacts().searches(); })
      .def("held_particles", &System::n_held)
      .def("distributions", &System::distributions)
      .def("add_constraint", &System::add_constraint, py::arg("shape"), py::arg("particle_type"))
      .def("constraint_forces", [](System const &s) { return s.nonbonded().constraint_forces(); })
      .def("nonbonded_energy",
           [](System const &s) { return s.nonbonded().energy(s.particles(), s.box_l()); })
      .def("compute_forces", &System::compute_forces)
      .def("restore",
           [](System &s, long long steps, double time, Rows3 const &forces) {
             std::vector<Vector3d> f(forces.rows());
             for (Eigen::Index i = 0; i < forces.rows(); ++i)
               f[i] = forces.row(i).transpose();
             s.restore(steps, time, f);
           })
      .def_property_readonly("forces_valid", &System::forces_valid)
      .def_property_readonly("set_up_version", &System::set_up_version)
      .def("soft_sphere_pairs",
           [](System const &s) { return soft_sphere_rows(s.nonbonded().pairs()); })
      .def("lb_coupling_state", [](System const &s) -> py::object {
        if (!s.lb_coupling())
          return py::none();
        auto const &c = *s.lb_coupling();
        return py::make_tuple(c.gamma(), coupling::to_string(c.scheme()), c.type_gammas());
      });
  def_vector_field<&Particles::pos>(c, "pos");
  def_vector_field<&Particles::vel>(c, "v");
  def_vector_field<&Particles::force>(c, "f", false); // the force calculation owns it
  def_vector_field<&Particles::ext_force>(c, "ext_force");
}

} // namespace cellflow::bindings
