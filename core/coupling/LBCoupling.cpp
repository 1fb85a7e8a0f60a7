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

void LBCoupling::add_forces(Particles &p, lb::LBFluid &fluid, double dt, bool spread,
                            Share const &share) const {
  // (a rank may hold no particle: it still takes part in the collectives)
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
  // each force is computed by the rank that interpolates there, which gives
  // it to the others
  fluid.interpolate_velocities(all ? p.pos : m_pos, consistent, m_u, consistent ? &m_self : nullptr,
                               false);
  int const n = coupled;
  auto const &comm = communication::Communicator::world();
  bool const shared = comm.size() > 1;
  double const weight = dt / fluid.params().tau; // share of one LB step
  m_force.resize(shared ? static_cast<std::size_t>(n) : 0);
  m_reaction.resize(static_cast<std::size_t>(n));
  {
    // Passes over the coupled particles k (particle i = k when all are
    // coupled, else m_coupled[k]) on the raw arrays (a Vector3d is three
    // contiguous doubles), vectorised when all are. Their forces go into
    // @p out, or are added to theirs (with the reaction for the fluid).
    auto const raw = [](auto &vectors) {
      return vectors.empty() ? nullptr : vectors.data()->data();
    };
    double *f = raw(p.force), *reaction = raw(m_reaction);
    double const *u = raw(m_u), *v = raw(p.vel), *self = m_self.data();
    int const *list = m_coupled.data();
    auto const pass = [&](auto every, auto consistent_scheme, double *out) {
      parallel_for_simd(n, [=](int k) {
        int const i = every ? k : list[k];
        double const xi = xi_of[type[i]];
        double const d = consistent_scheme ? 1. + 0.5 * xi * dt * self[k] : 1.;
        for (int c = 0; c < 3; ++c) {
          double const fc = consistent_scheme ? xi * (u[3 * k + c] - v[3 * i + c]) / d
                                              : xi * (u[3 * k + c] - v[3 * i + c]);
          if (out) {
            out[3 * k + c] = fc;
          } else {
            f[3 * i + c] += fc;
            reaction[3 * k + c] = -weight * fc;
          }
        }
      });
    };
    auto const forces = [&](double *out) { // (the flags as types: no branch in the loops)
      auto const with = [&](auto every) {
        if (consistent)
          pass(every, std::true_type{}, out);
        else
          pass(every, std::false_type{}, out);
      };
      if (all)
        with(std::true_type{});
      else
        with(std::false_type{});
    };
    if (shared) {
      // Every rank gets each force from its owner, then adds them in order.
      // (The others' forces, computed here from -0 velocities, are overwritten.)
      forces(raw(m_force));
      share(m_force.data(), n, fluid.answers().data(), all ? nullptr : list);
      double const *shared_f = raw(m_force);
      if (all) { // as one array of 3n doubles
        parallel_for_simd(3 * n, [=](int k) {
          f[k] += shared_f[k];
          reaction[k] = -weight * shared_f[k];
        });
      } else {
        parallel_for(n, [=](int k) {
          for (int c = 0; c < 3; ++c) {
            f[3 * list[k] + c] += shared_f[3 * k + c];
            reaction[3 * k + c] = -weight * shared_f[3 * k + c];
          }
        });
      }
    } else { // one rank: every force is its own, added at once
      forces(nullptr);
    }
  }
  if (spread)
    fluid.spread_forces(m_reaction);
}

} // namespace cellflow::coupling
