/// @file Local membrane elasticity of ESPResSo's object-in-fluid model, per edge.
///
/// For every edge b-c with wings a and d (triangles (a, b, c) and (c, b, d)):
///  - stretching: lambda = L/L0, L = |b - c|,
///      F_b = -(ks kappa(lambda) + kslin) (L - L0) (b - c)/L,   F_c = -F_b,
///    with the neo-Hookean factor kappa = (lambda^0.5 + lambda^-2.5)/(lambda + lambda^-3)
///    (the paper's eq. 4). Energy: ks L0^2 int_1^lambda kappa(s)(s - 1) ds + kslin (L-L0)^2/2.
///    ks, kslin: force/length (mN/m in the paper's units);
///  - bending: E = kb (phi - phi0)^2 / 2 with phi the dihedral_angle(); the forces
///    are its exact gradient (ESPResSo >= 4.1.3), so they carry no net force or
///    torque. kb: energy (force x length);
///  - local area: for each of the two triangles (area A, reference A0, centroid T,
///    m_i = T - P_i), F_i = kal (A - A0) m_i / (3 sum_j |m_j|^2). Every triangle
///    is visited from its three edges, so it gets kal (A - A0) m_i / sum |m_j|^2
///    in total. Not an exact gradient: it pulls the nodes toward (or pushes them
///    away from) the centroid. With AreaForces::gradient instead
///    F_i = -(kal/2) ((A - A0)/A0) dA/dP_i, the gradient of
///    kal sum (A - A0)^2/(4 A0): the same stiffness as ESPResSo's force against a
///    small uniform dilation, but it also resists a triangle's flattening, where
///    m_i lies along the flattened triangle (doc/oif.md). kal: force/length;
///  - membrane viscosity: F_b = kvisc [(b - c).(v_c - v_b)/|b - c|^2] (b - c),
///    F_c = -F_b (dissipative). kvisc: force x time/length.
#pragma once

#include "bonded_interactions/AreaForces.hpp"
#include "bonded_interactions/CellView.hpp"
#include "bonded_interactions/kernels.hpp"

#include <cmath>

namespace cellflow::bonded {

struct OifLocalForces {
  /// @throws std::invalid_argument for a negative or non-finite modulus, or
  ///         when both ks and kslin are > 0 (they are alternatives).
  OifLocalForces(double ks, double kslin, double kb, double kal, double kvisc,
                 AreaForces area_forces = AreaForces::espresso);

  void add_forces(CellView const &cell) const;
  /// The forces of the edges (stretching, bending, viscosity), with the local
  /// area term added to @p triangles for a pass shared with other terms.
  void add_forces(CellView const &cell, TriangleSums &triangles) const;
  /// The same on each cell of @p batch, cell l's triangle terms in @p triangles[l].
  void add_forces(CellBatch const &batch, TriangleSums *triangles) const;
  bool uses_velocities() const { return kvisc > 0.; }
  /// Energy of the conservative terms (stretching, bending) plus the local
  /// area's: kal sum (A - A0)^2/(4 A0), its potential, with AreaForces::gradient;
  /// with ESPResSo's force, which has none, kal sum (A - A0)^2/(2 A0) for
  /// monitoring.
  double energy(CellView const &cell) const;

  /// The neo-Hookean factor kappa(lambda) of the paper's eq. (4):
  /// (lambda^0.5 + lambda^-2.5) / (lambda + lambda^-3) = lambda^0.5 (lambda^3 + 1) / (lambda^4 +
  /// 1), one square root and one division (inline: the edge loop vectorises over it).
  static double neo_hookean_kappa(double lambda) {
    double const l2 = lambda * lambda;
    return std::sqrt(lambda) * (l2 * lambda + 1.) / (l2 * l2 + 1.);
  }
  /// int_1^lambda kappa(s) (s - 1) ds (stretching energy per ks L0^2).
  static double neo_hookean_energy(double lambda);

  double ks, kslin, kb, kal, kvisc;
  AreaForces area_forces;
};

} // namespace cellflow::bonded
