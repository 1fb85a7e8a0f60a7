/// @file Building blocks of the vectorised membrane loops.
///
/// A term's loop over edges or triangles is a `#pragma omp simd` loop that
/// computes every item's forces on its nodes from gathered node positions
/// into per-item arrays; then each node sums its shares (add_shares()), in a
/// register. Adding each item's forces to its nodes in turn, as before, made
/// chains of stores and reloads of the forces of shared nodes (a third of
/// the edge loop). Positions are read as plain doubles (an Eigen Vector3d is
/// three contiguous doubles) into the small V3 below, which GCC vectorises
/// where it does not vectorise Eigen's 3-vectors.
#pragma once

#include "bonded_interactions/AreaForces.hpp"
#include "bonded_interactions/CellView.hpp"
#include "utils/aligned_vector.hpp"

#include <algorithm>
#include <cmath>

namespace cellflow::bonded {

/// This thread's scratch of at least @p n doubles for the per-item forces
/// (grown once; no allocation in a step).
inline double *item_forces(std::size_t n) {
  thread_local aligned_vector<double> scratch;
  if (scratch.size() < n)
    scratch.resize(n);
  return scratch.data();
}

/// Adds to each node its shares of @p out, the forces of @p n_items items laid
/// out as @p incidence says, in the order of a loop over the items.
inline void add_shares(oif::Incidence const &incidence, double const *out, int n_items,
                       Vector3d *force) {
  int const *begin = incidence.begin.data();
  int const *slot = incidence.slot.data();
  int const n_nodes = static_cast<int>(incidence.begin.size()) - 1;
  for (int i = 0; i < n_nodes; ++i) {
    Vector3d f = force[i];
    for (int s = begin[i]; s < begin[i + 1]; ++s) {
      int const at = slot[s];
      f += Vector3d(out[at], out[at + n_items], out[at + 2 * n_items]);
    }
    force[i] = f;
  }
}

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
  int const n = static_cast<int>(triangles.size());
  double *const out = item_forces(9 * static_cast<std::size_t>(n)); // f0, f1, f2 (x, y, z)
  oif::Triangle const *tri = triangles.data();
#pragma omp simd
  for (int t = 0; t < n; ++t) {
    V3 const p0 = load(xs, tri[t][0]), p1 = load(xs, tri[t][1]), p2 = load(xs, tri[t][2]);
    V3 const normal2 = cross(p1 - p0, p2 - p0);
    double const norm2 = std::sqrt(dot(normal2, normal2));
    double const area = 0.5 * norm2;
    V3 f0, f1, f2;
    if constexpr (form == AreaForces::espresso) {
      V3 const centroid = (1. / 3.) * (p0 + p1 + p2);
      V3 const m0 = centroid - p0, m1 = centroid - p1, m2 = centroid - p2;
      double const fac = alpha(area, t) / (dot(m0, m0) + dot(m1, m1) + dot(m2, m2));
      f0 = fac * m0, f1 = fac * m1, f2 = fac * m2;
    } else {
      double const fac = norm2 > 0. ? 0.5 * alpha(area, t) / norm2 : 0.;
      f0 = fac * cross(normal2, p2 - p1), f1 = fac * cross(normal2, p0 - p2),
      f2 = fac * cross(normal2, p1 - p0);
    }
    f0 = f0 + beta * normal2, f1 = f1 + beta * normal2, f2 = f2 + beta * normal2;
    out[t] = f0.x, out[n + t] = f0.y, out[2 * n + t] = f0.z;
    out[3 * n + t] = f1.x, out[4 * n + t] = f1.y, out[5 * n + t] = f1.z;
    out[6 * n + t] = f2.x, out[7 * n + t] = f2.y, out[8 * n + t] = f2.z;
  }
  add_shares(cell.mesh.triangle_incidence(), out, n, cell.force);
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
