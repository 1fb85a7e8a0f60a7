/// @file Dissipative coupling of particles to the LB fluid (the paper's Section 2.3):
/// each coupled particle feels F = xi (u(x) - v), u trilinearly interpolated
/// from the 8 lattice nodes around it, and -F is spread back onto the same
/// nodes with the same weights, so fluid + particle momentum is conserved.
///
/// It runs in the force calculation of a time step, after the first
/// velocity-Verlet half step: positions x(t + dt), velocities v(t + dt/2).
/// Two schemes:
///  - espresso (default, ESPResSo 4.x, on which the paper calibrated xi):
///    u = sum w j/rho of the current populations, without the half-force
///    term; F = xi (u - v) explicitly.
///  - consistent: u includes half of every force density that acts in the
///    coming LB collision, i.e. (j + f/2)/rho with f the external force and
///    the particle's own reaction -F, which makes the fluid velocity the
///    mid-step value matching v(t + dt/2). The own-reaction term is implicit:
///    F = xi (u0 - v) / (1 + xi dt c / 2), c = sum w^2/(rho a^3) (the reaction
///    of the other particles on shared nodes is not included in u).
/// The reaction -F dt/tau is accumulated for the next LB step (when tau > dt
/// the fluid receives the mean over the tau/dt time steps).
#pragma once

#include "lb/LBFluid.hpp"
#include "particles/Particles.hpp"

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace cellflow::coupling {

enum class Scheme { espresso, consistent };

/// "espresso" or "consistent"; throws std::invalid_argument otherwise.
Scheme scheme_from_string(std::string const &name);
std::string to_string(Scheme scheme);

class LBCoupling {
public:
  /// @param gamma default friction (force/velocity) of every particle; > 0.
  LBCoupling(double gamma, Scheme scheme);

  double gamma() const { return m_gamma; }
  Scheme scheme() const { return m_scheme; }
  /// A friction for the particles of one type (e.g. one cell type, formula 14);
  /// 0 switches the coupling off for that type.
  void set_type_gamma(int type, double gamma);
  std::map<int, double> const &type_gammas() const { return m_type_gamma; }
  double gamma_of(int type) const;

  /// With several ranks, gives every rank that holds a particle the coupling
  /// force computed by the rank that answers for it: share(f, n, owner,
  /// particle) with item k the force of particle particle[k] (k if null),
  /// computed by rank owner[k].
  using Share = std::function<void(Vector3d *f, int n, int const *owner, int const *particle)>;

  /// Adds the coupling forces to p.force; with @p spread the reactions go to
  /// the fluid (false for the force calculation at the start of a run, whose
  /// fluid step has already been done). All velocities are interpolated
  /// first, then all forces computed and spread in one batch: the result does
  /// not depend on the order of the particles or the number of threads.
  /// @param share see Share (not called on one rank)
  void add_forces(Particles &p, lb::LBFluid &fluid, double dt, bool spread,
                  Share const &share) const;

  /// Stability of the explicit friction step for one particle: it relaxes
  /// v - u at the rate xi (1/m + c) per unit time, c = sum w^2/(rho a^3) the
  /// fluid's share (8/27 of 1/(rho a^3) on average over positions; the
  /// consistent scheme treats it implicitly, c = 0); forward Euler on it is
  /// unstable from xi dt (1/m + c) = 2 on. A necessary condition only: the
  /// stiffness of a membrane and nodes that share lattice nodes lower the
  /// limit; the Python layer checks those too (cellflow.stability).
  /// With the paper's sphere it rejects xi = 6 (ESPResSo crashes there) and
  /// accepts its Table 2 value 4.14 for 0.25 pg nodes.
  /// @param fluid_mass rho agrid^3, the fluid mass of one lattice cell.
  static double stability_ratio(double xi, double dt, double mass, double fluid_mass,
                                Scheme scheme);
  /// The smallest node mass with stability_ratio() <= @p limit (< 2 for a
  /// margin); +inf if no mass is enough (the fluid's share alone exceeds it).
  static double min_stable_mass(double xi, double dt, double fluid_mass, Scheme scheme,
                                double limit);
  /// @throws StabilityError naming the first particle whose ratio is >= 2.
  void check_stability(Particles const &p, lb::LBParameters const &fluid, double dt) const;

private:
  /// Friction per particle type 0 .. max type of @p p (m_gamma where not set).
  std::vector<double> const &gamma_table(Particles const &p) const;

  double m_gamma;
  Scheme m_scheme;
  std::map<int, double> m_type_gamma;
  // buffers reused every step
  mutable std::vector<double> m_gamma_table;
  mutable std::vector<int> m_coupled;
  mutable std::vector<Vector3d> m_pos, m_u, m_force, m_reaction;
  mutable std::vector<double> m_self;
};

} // namespace cellflow::coupling
