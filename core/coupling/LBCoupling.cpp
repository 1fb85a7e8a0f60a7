#include "coupling/LBCoupling.hpp"

#include "communication/Communicator.hpp"

#include "utils/errors.hpp"
#include "utils/parallel.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <type_traits>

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

double LBCoupling::stability_ratio(double xi, double dt, double mass, double fluid_mass,
                                   Scheme scheme) {
  double const fluid_share = scheme == Scheme::espresso ? 8. / 27. / fluid_mass : 0.;
  return xi * dt * (1. / mass + fluid_share);
}

double LBCoupling::min_stable_mass(double xi, double dt, double fluid_mass, Scheme scheme,
                                   double limit) {
  double const fluid_share = scheme == Scheme::espresso ? 8. / 27. / fluid_mass : 0.;
  double const inverse_mass = limit / (xi * dt) - fluid_share;
  return inverse_mass > 0. ? 1. / inverse_mass : INFINITY;
}

void LBCoupling::check_stability(Particles const &p, lb::LBParameters const &fluid,
                                 double dt) const {
  double const fluid_mass = fluid.density_lu();
  bool const explicit_fluid = m_scheme == Scheme::espresso;
  auto const &gamma = gamma_table(p);
  for (int i = 0; i < p.size(); ++i) {
    double const xi = gamma[p.type[i]];
    double const ratio = stability_ratio(xi, dt, p.mass[i], fluid_mass, m_scheme);
    if (ratio < 2.)
      continue;
    std::ostringstream msg;
    msg << "LB coupling: gamma * time_step * (1/mass"
        << (explicit_fluid ? " + (8/27)/(rho agrid^3)" : "") << ") = " << ratio << " for particle "
        << i << " (gamma " << xi << ", time_step " << dt << ", mass " << p.mass[i];
    if (explicit_fluid)
      msg << ", rho agrid^3 " << fluid_mass;
    msg << "); the explicit friction step is unstable from 2 on: use a smaller time step, "
           "heavier nodes (at least "
        << min_stable_mass(xi, dt, fluid_mass, m_scheme, 2.) << ")"
        << (explicit_fluid ? " or scheme='consistent'" : "");
    throw StabilityError(msg.str());
  }
}

std::vector<double> const &LBCoupling::gamma_table(Particles const &p) const {
  int max_type = 0;
  for (int t : p.type)
    max_type = std::max(max_type, t);
  m_gamma_table.assign(static_cast<std::size_t>(max_type) + 1, m_gamma);
  for (auto const &[type, gamma] : m_type_gamma)
    if (type <= max_type)
      m_gamma_table[type] = gamma;
  return m_gamma_table;
}

void LBCoupling::add_forces(Particles &p, lb::LBFluid &fluid, double dt, bool spread) const {
  if (p.size() == 0)
    return;
  bool const consistent = m_scheme == Scheme::consistent;
  auto const &gamma = gamma_table(p);
  // The coupled particles: all of them, as a rule (then no list of them and
  // no copy of their positions).
  int const *type = p.type.data();
  double const *xi_of = gamma.data();
  int coupled = 0;
#pragma omp simd reduction(+ : coupled)
  for (int i = 0; i < p.size(); ++i)
    coupled += xi_of[type[i]] > 0.;
  bool const all = coupled == p.size();
  m_coupled.clear();
  if (!all)
    for (int i = 0; i < p.size(); ++i)
      if (gamma[p.type[i]] > 0.)
        m_coupled.push_back(i);
  m_pos.resize(all ? 0 : m_coupled.size());
  if (!all)
    parallel_for(static_cast<int>(m_coupled.size()),
                 [&](int k) { m_pos[k] = p.pos[m_coupled[k]]; });
  auto const particle = [&](int k) { return all ? k : m_coupled[k]; };
  // each force is computed by the rank that interpolates there, which gives
  // it to the others
  fluid.interpolate_velocities(all ? p.pos : m_pos, consistent, m_u, consistent ? &m_self : nullptr,
                               false);
  int const *owner = fluid.answers().data();
  int const n = coupled;
  auto const &comm = communication::Communicator::world();
  bool const shared = comm.size() > 1;
  double const weight = dt / fluid.params().tau; // share of one LB step
  m_force.resize(shared ? static_cast<std::size_t>(n) : 0);
  m_reaction.resize(static_cast<std::size_t>(n));
  auto const add = [&](int k, Vector3d const &f) {
    p.force[particle(k)] += f;
    m_reaction[k] = -weight * f;
  };
  auto const force_of = [&](int k) {
    int const i = particle(k);
    double const xi = gamma[p.type[i]];
    Vector3d f = xi * (m_u[k] - p.vel[i]);
    if (consistent)
      f /= 1. + 0.5 * xi * dt * m_self[k];
    return f;
  };
  // Every particle coupled, as a rule (n > 0): the loops on the raw arrays,
  // vectorised (a Vector3d is three contiguous doubles).
  auto const raw = [](auto &vectors) { return vectors.data()->data(); };
  // the forces of all particles, into @p out, or added to theirs
  auto const all_forces = [&](auto consistent_scheme, double *out) {
    double *f = raw(p.force), *reaction = raw(m_reaction);
    double const *u = raw(m_u), *v = raw(p.vel), *self = m_self.data();
    parallel_for_simd(n, [=](int i) {
      double const xi = xi_of[type[i]];
      double const d = consistent_scheme ? 1. + 0.5 * xi * dt * self[i] : 1.;
      for (int c = 0; c < 3; ++c) {
        double const fc = consistent_scheme ? xi * (u[3 * i + c] - v[3 * i + c]) / d
                                            : xi * (u[3 * i + c] - v[3 * i + c]);
        if (out) {
          out[3 * i + c] = fc;
        } else {
          f[3 * i + c] += fc;
          reaction[3 * i + c] = -weight * fc;
        }
      }
    });
  };
  auto const forces = [&](double *out) {
    if (consistent)
      all_forces(std::true_type{}, out);
    else
      all_forces(std::false_type{}, out);
  };
  if (shared) { // every rank gets every force from its owner, then adds them in order
    int const me = comm.rank();
    if (all) { // (the others' forces, from the -0 velocities, are overwritten)
      forces(raw(m_force));
    } else {
      parallel_for(n, [&](int k) {
        if (owner[k] == me)
          m_force[k] = force_of(k);
      });
    }
    comm.share_owned(m_force.data(), m_force.size(), owner);
    if (all) {
      double *f = raw(p.force), *reaction = raw(m_reaction);
      double const *shared_f = raw(m_force);
      parallel_for_simd(3 * n, [=](int k) {
        f[k] += shared_f[k];
        reaction[k] = -weight * shared_f[k];
      });
    } else {
      parallel_for(n, [&](int k) { add(k, m_force[k]); });
    }
  } else if (all) { // one rank: every force is its own, added at once
    forces(nullptr);
  } else {
    parallel_for(n, [&](int k) { add(k, force_of(k)); });
  }
  if (spread)
    fluid.spread_forces(m_reaction);
}

} // namespace cellflow::coupling
