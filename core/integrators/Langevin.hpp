/// @file Langevin thermostat for runs without a fluid (ESPResSo's set_langevin).
///
/// F = -gamma v + sqrt(2 gamma kT / dt) xi, xi standard normal, evaluated in the
/// force calculation with v(t + dt/2) like ESPResSo. The noise is counter-based
/// (a hash of seed, step, particle and component), so a run is reproducible and a
/// restarted run draws the same numbers as an uninterrupted one.
#pragma once

#include "particles/Particles.hpp"

#include <cstdint>

namespace cellflow {

struct Langevin {
  /// @throws std::invalid_argument for kT < 0 or gamma <= 0.
  Langevin(double kT, double gamma, std::uint64_t seed);

  void add_forces(Particles &p, long long step, double dt) const;
  /// The friction step v -> v (1 - gamma dt/m) is unstable from gamma dt/m = 2 on.
  /// @throws StabilityError naming the first particle beyond it.
  void check_stability(Particles const &p, double dt) const;
  /// Standard normal number for (step, particle, component).
  double gaussian(long long step, int particle, int component) const;

  double kT, gamma;
  std::uint64_t seed;
};

} // namespace cellflow
