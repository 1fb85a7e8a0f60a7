/// @file Building blocks of the vectorised membrane loops.
///
/// A term's loop over edges or triangles runs in batches: a `#pragma omp simd`
/// loop computes the forces of a batch from gathered node positions into
/// arrays, then a scalar loop adds them to the nodes (several items share a
/// node, so that part cannot be vectorised). Positions are read as plain
/// doubles (an Eigen Vector3d is three contiguous doubles) into the small V3
/// below, which GCC vectorises where it does not vectorise Eigen's 3-vectors.
#pragma once

#include "bonded_interactions/AreaForces.hpp"
#include "bonded_interactions/CellView.hpp"

#include <algorithm>
#include <cmath>

namespace cellflow::bonded {

/// Items per batch of a vectorised membrane loop.
constexpr int batch_size = 64;

struct V3 {
  double x, y, z;
};
inline V3 operator+(V3 const &a, V3 const &b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
inline V3 operator-(V3 const &a, V3 const &b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
inline V3 operator*(double s, V3 const &a) {
  return {s * a.x, s * a.y, s * a.z};
}
inline double dot(V3 const &a, V3 const &b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
inline V3 cross(V3 const &a, V3 const &b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
/// Node @p i of a position (or velocity) array seen as doubles.
inline V3 load(double const *x, int i) {
  return {x[3 * i], x[3 * i + 1], x[3 * i + 2]};
}

/// For every triangle t of the cell, with P_j its nodes, A its area, T its
/// centroid, m_j = T - P_j and N = (P1 - P0) x (P2 - P0) (outward, |N| = 2A):
///   espresso: F_j += alpha(A, t) / (|m_0|^2 + |m_1|^2 + |m_2|^2) m_j + beta N,
///   gradient: F_j += alpha(A, t) dA/dP_j + beta N.
/// The local-area, global-area and volume terms all have this form. A
/// triangle of zero area has no area gradient, and gets none of that part.
template <AreaForces form, typename Alpha>
void add_triangle_forces(CellView const &cell, Alpha alpha, double beta) {
  auto const &triangles = cell.mesh.triangles();
  double const *xs = cell.pos[0].data();
  Vector3d *force = cell.force;
  int const n = static_cast<int>(triangles.size());
  alignas(64) double out[9][batch_size];
  for (int t0 = 0; t0 < n; t0 += batch_size) {
    int const m = std::min(batch_size, n - t0);
    oif::Triangle const *batch = triangles.data() + t0;
#pragma omp simd
    for (int j = 0; j < m; ++j) {
      V3 const p0 = load(xs, batch[j][0]), p1 = load(xs, batch[j][1]), p2 = load(xs, batch[j][2]);
      V3 const normal2 = cross(p1 - p0, p2 - p0);
      double const norm2 = std::sqrt(dot(normal2, normal2));
      double const area = 0.5 * norm2;
      V3 f0, f1, f2;
      if constexpr (form == AreaForces::espresso) {
        V3 const centroid = (1. / 3.) * (p0 + p1 + p2);
        V3 const m0 = centroid - p0, m1 = centroid - p1, m2 = centroid - p2;
        double const fac = alpha(area, t0 + j) / (dot(m0, m0) + dot(m1, m1) + dot(m2, m2));
        f0 = fac * m0, f1 = fac * m1, f2 = fac * m2;
      } else {
        double const fac = norm2 > 0. ? 0.5 * alpha(area, t0 + j) / norm2 : 0.;
        f0 = fac * cross(normal2, p2 - p1), f1 = fac * cross(normal2, p0 - p2),
        f2 = fac * cross(normal2, p1 - p0);
      }
      f0 = f0 + beta * normal2, f1 = f1 + beta * normal2, f2 = f2 + beta * normal2;
      out[0][j] = f0.x, out[1][j] = f0.y, out[2][j] = f0.z;
      out[3][j] = f1.x, out[4][j] = f1.y, out[5][j] = f1.z;
      out[6][j] = f2.x, out[7][j] = f2.y, out[8][j] = f2.z;
    }
    for (int j = 0; j < m; ++j)
      for (int q = 0; q < 3; ++q)
        force[batch[j][q]] += Vector3d(out[3 * q][j], out[3 * q + 1][j], out[3 * q + 2][j]);
  }
}

/// The triangle terms of a cell (local area, global area, volume) as the
/// alpha(A, t) and beta of add_triangle_forces(), summed over the interactions
/// of its type, so that one pass over the triangles applies them all:
///   espresso: alpha(A, t) = per_area A + local (A - A0_t),
///   gradient: alpha(A, t) = constant + local (A - A0_t) / A0_t.
struct TriangleTerms {
  double per_area = 0., local = 0., constant = 0., beta = 0.;
  bool active = false; ///< a term was added
};

/// The triangle terms of a cell for each area form (a cell type normally uses one).
struct TriangleSums {
  TriangleTerms espresso, gradient;
  /// The terms of @p form, marked active (an interaction adds to them).
  TriangleTerms &of(AreaForces form) {
    TriangleTerms &terms = form == AreaForces::espresso ? espresso : gradient;
    terms.active = true;
    return terms;
  }
  /// One pass over the triangles for each form with terms.
  void apply(CellView const &cell) const {
    double const *a0 = cell.reference.triangle_area.data();
    if (espresso.active) {
      double const per_area = espresso.per_area, local = espresso.local;
      add_triangle_forces<AreaForces::espresso>(
          cell, [=](double area, int t) { return per_area * area + local * (area - a0[t]); },
          espresso.beta);
    }
    if (gradient.active) {
      double const constant = gradient.constant, local = gradient.local;
      add_triangle_forces<AreaForces::gradient>(
          cell, [=](double area, int t) { return constant + local * (area - a0[t]) / a0[t]; },
          gradient.beta);
    }
  }
};

} // namespace cellflow::bonded
