#include "coupling/LBCoupling.hpp"

#include "utils/errors.hpp"

#include <cmath>

namespace cellflow::coupling {

Scheme scheme_from_string(std::string const &name) {
  if (name == "espresso")
    return Scheme::espresso;
  if (name == "consistent")
    return Scheme::consistent;
  require(false, "LB coupling", "scheme", "'espresso' or 'consistent'", "'" + name + "'");
  return Scheme::espresso;
}

std::string to_string(Scheme scheme) {
  return scheme == Scheme::espresso ? "espresso" : "consistent";
}

LBCoupling::LBCoupling(double gamma, Scheme scheme) : m_gamma(gamma), m_scheme(scheme) {
  require(std::isfinite(gamma) && gamma > 0., "LB coupling", "gamma", "> 0", gamma);
}

void LBCoupling::set_type_gamma(int type, double gamma) {
  require(type >= 0, "LB coupling", "particle_type", ">= 0", type);
  require(std::isfinite(gamma) && gamma >= 0., "LB coupling", "gamma", ">= 0", gamma);
  m_type_gamma[type] = gamma;
}

double LBCoupling::gamma_of(int type) const {
  auto const it = m_type_gamma.find(type);
  return it == m_type_gamma.end() ? m_gamma : it->second;
}

double LBCoupling::max_stability_ratio(Particles const &p, double dt) const {
  double ratio = 0.;
  for (int i = 0; i < p.size(); ++i)
    ratio = std::max(ratio, gamma_of(p.type[i]) * dt / p.mass[i]);
  return ratio;
}

void LBCoupling::add_forces(Particles &p, lb::LBFluid &fluid, double dt, bool spread) const {
  int const n = p.size();
  bool const consistent = m_scheme == Scheme::consistent;
  // All velocities first, then all forces: the result does not depend on the
  // order of the particles.
  m_u.resize(n);
  m_self.resize(n);
  for (int i = 0; i < n; ++i)
    if (gamma_of(p.type[i]) > 0.)
      m_u[i] = fluid.interpolate_velocity(p.pos[i], consistent, &m_self[i]);
  double const weight = dt / fluid.params().tau; // share of one LB step
  for (int i = 0; i < n; ++i) {
    double const xi = gamma_of(p.type[i]);
    if (xi == 0.)
      continue;
    Vector3d f = xi * (m_u[i] - p.vel[i]);
    if (consistent)
      f /= 1. + 0.5 * xi * dt * m_self[i];
    p.force[i] += f;
    if (spread)
      fluid.spread_force(p.pos[i], -weight * f);
  }
}

} // namespace cellflow::coupling
