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
  double const limit2 = 0.25 * skin * skin;
  return first_index(n, [&](int i) { return (pos[i] - built_at[i]).squaredNorm() > limit2; }) == n;
}

} // namespace cellflow::nonbonded
