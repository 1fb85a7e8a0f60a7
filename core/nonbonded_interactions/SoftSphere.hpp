/// @file Soft-sphere repulsion (ESPResSo's soft_sphere), between particles and
/// between a particle and a wall: V(d) = a d^-n for 0 < d < cutoff, with
/// d = r - offset (r the centre distance, or the distance to a shape surface).
#pragma once

#include "utils/errors.hpp"

#include <cmath>

namespace cellflow::nonbonded {

struct SoftSphere {
  /// @throws std::invalid_argument for a < 0, n <= 0, cutoff <= 0 or offset < 0.
  SoftSphere(double a_, double n_, double cutoff_, double offset_)
      : a(a_), n(n_), cutoff(cutoff_), offset(offset_) {
    require(std::isfinite(a) && a >= 0., "SoftSphere", "a", ">= 0", a);
    require(std::isfinite(n) && n > 0., "SoftSphere", "n", "> 0", n);
    require(std::isfinite(cutoff) && cutoff > 0., "SoftSphere", "cutoff", "> 0", cutoff);
    require(std::isfinite(offset) && offset >= 0., "SoftSphere", "offset", ">= 0", offset);
  }
  /// Largest centre distance with a non-zero force.
  double range() const { return cutoff + offset; }
  /// Repulsive force magnitude -dV/dr at surface distance d = r - offset > 0.
  double force(double d) const { return d < cutoff ? n * a * std::pow(d, -n - 1.) : 0.; }
  /// +inf for an overlap (d <= 0).
  double energy(double d) const {
    return d <= 0. ? INFINITY : (d < cutoff ? a * std::pow(d, -n) : 0.);
  }

  double a, n, cutoff, offset;
};

} // namespace cellflow::nonbonded
