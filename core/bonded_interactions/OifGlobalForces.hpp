/// @file Global membrane elasticity of ESPResSo's object-in-fluid model, per cell.
///
/// S and V are summed over all triangles of the cell first, then for every
/// triangle (area A_t, centroid T, m_j = T - P_j, unit inward normal n_in):
///  - global area: F_j = kag A_t ((S - S0)/S0) m_j / sum_k |m_k|^2 (toward the
///    centroid when the cell is too large; not an exact gradient). When S < S0
///    a node between a large and a small triangle is pushed into the small one,
///    which shrinks further: a cell held below its area degenerates
///    (doc/oif.md). With AreaForces::gradient instead
///    F_j = -(kag/2) ((S - S0)/S0) dS/dP_j, the gradient of kag (S - S0)^2/(4 S0)
///    (the same stiffness against a small uniform dilation);
///  - volume: each vertex gets kv ((V - V0)/V0) A_t n_in / 3. Summed over the
///    triangles around a node this is exactly -dE/dx of E = kv (V - V0)^2 / (2 V0).
/// kag: force/length; kv: force/length^2 (pressure).
#pragma once

#include "bonded_interactions/AreaForces.hpp"
#include "bonded_interactions/CellView.hpp"
#include "bonded_interactions/kernels.hpp"

namespace cellflow::bonded {

struct OifGlobalForces {
  /// @throws std::invalid_argument for a negative or non-finite modulus.
  OifGlobalForces(double kag, double kv, AreaForces area_forces = AreaForces::espresso);

  void add_forces(CellView const &cell) const;
  /// Adds the terms to @p triangles, for a pass shared with other terms.
  void add_forces(CellView const &cell, TriangleSums &triangles) const;
  /// The same on each cell of @p batch, cell l's triangle terms in @p triangles[l].
  void add_forces(CellBatch const &batch, TriangleSums *triangles) const;
  bool uses_velocities() const { return false; }
  /// kv (V - V0)^2/(2 V0) plus kag (S - S0)^2/(4 S0), the global area's
  /// potential, with AreaForces::gradient, or kag (S - S0)^2/(2 S0) for
  /// monitoring with ESPResSo's force, which has none.
  double energy(CellView const &cell) const;

  double kag, kv;
  AreaForces area_forces;
};

/// Surface and volume of a cell (volume > 0 for outward orientation).
struct SurfaceVolume {
  double surface = 0., volume = 0.;
};
SurfaceVolume surface_volume(CellView const &cell);

} // namespace cellflow::bonded
