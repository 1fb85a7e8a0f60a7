/// @file Global membrane elasticity of ESPResSo's object-in-fluid model, per cell.
///
/// S and V are summed over all triangles of the cell first, then for every
/// triangle (area A_t, centroid T, m_j = T - P_j, unit inward normal n_in):
///  - global area: F_j = kag A_t ((S - S0)/S0) m_j / sum_k |m_k|^2 (toward the
///    centroid when the cell is too large; not an exact gradient);
///  - volume: each vertex gets kv ((V - V0)/V0) A_t n_in / 3. Summed over the
///    triangles around a node this is exactly -dE/dx of E = kv (V - V0)^2 / (2 V0).
/// kag: force/length; kv: force/length^2 (pressure).
#pragma once

#include "bonded_interactions/CellView.hpp"

namespace cellflow::bonded {

struct OifGlobalForces {
  /// @throws std::invalid_argument for a negative or non-finite modulus.
  OifGlobalForces(double kag, double kv);

  void add_forces(CellView const &cell) const;
  /// kv (V - V0)^2/(2 V0) plus, for monitoring, kag (S - S0)^2/(2 S0).
  double energy(CellView const &cell) const;

  double kag, kv;
};

/// Surface and volume of a cell (volume > 0 for outward orientation).
struct SurfaceVolume {
  double surface = 0., volume = 0.;
};
SurfaceVolume surface_volume(CellView const &cell);

} // namespace cellflow::bonded
