/// @file The rebuild rule shared by the Verlet lists of the soft-sphere pairs
/// and of the membrane contact's candidates.
#pragma once

#include "utils/Vector.hpp"
#include "utils/parallel.hpp"

#include <vector>

namespace cellflow::nonbonded {

/// Whether a list built at positions @p built_at with @p skin still holds at
/// @p pos: the same number of particles, none moved more than skin/2.
inline bool within_half_skin(std::vector<Vector3d> const &pos,
                             std::vector<Vector3d> const &built_at, double skin) {
  int const n = static_cast<int>(pos.size());
  if (static_cast<int>(built_at.size()) != n)
    return false;
  if (n == 0)
    return true;
  double const limit2 = 0.25 * skin * skin;
  // one vectorised pass over the raw arrays (a Vector3d is three contiguous doubles)
  double const *x = pos.data()->data(), *x0 = built_at.data()->data();
  return !any_simd(n, [=](std::ptrdiff_t i) {
    double const dx = x[3 * i] - x0[3 * i], dy = x[3 * i + 1] - x0[3 * i + 1],
                 dz = x[3 * i + 2] - x0[3 * i + 2];
    return dx * dx + dy * dy + dz * dz > limit2;
  });
}

} // namespace cellflow::nonbonded
