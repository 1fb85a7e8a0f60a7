/// @file Building blocks of the vectorised membrane loops.
///
/// A term's loop over edges or triangles is a `#pragma omp simd` loop that
/// computes every item's forces on its nodes from the node positions into
/// per-item arrays; then each node sums its shares (add_shares()), in a
/// register. Adding each item's forces to its nodes in turn, as before, made
/// chains of stores and reloads of the forces of shared nodes (a third of
/// the edge loop). Positions are read as plain doubles into the small V3
/// below, which GCC vectorises where it does not vectorise Eigen's 3-vectors.
///
/// One cell's loop is vectorised over its items and gathers every node
/// coordinate it reads (about 27,000 per cell and step). Eight cells of one
/// type (a CellBatch) are instead copied into a lane-major layout (Lanes),
/// the loop goes over the items and is vectorised over the cells: an
/// item's coordinates on the eight cells are contiguous loads, and each node
/// sums its shares as eight lanes. Both are one loop body (for_items()), and
/// each lane computes what its cell alone computes, bit for bit.
#pragma once

#include "bonded_interactions/AreaForces.hpp"
#include "bonded_interactions/CellView.hpp"
#include "utils/aligned_vector.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>

namespace cellflow::bonded {

/// This thread's scratch of at least @p n doubles for the per-item forces
/// (grown once; no allocation in a step).
inline double *item_forces(std::size_t n) {
  thread_local aligned_vector<double> scratch;
  if (scratch.size() < n)
    scratch.resize(n);
  return scratch.data();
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

/// The node arrays of L cells of one type, lane-major: coordinate c of node i
/// of lane l is at (3 i + c) L + l. One cell (L = 1) is its particle arrays
/// seen as doubles (an Eigen Vector3d is three contiguous doubles); a
/// CellBatch is L = CellBatch::lanes cells copied into that layout.
template <int L> struct Lanes {
  oif::Mesh const &mesh;
  MeshReference const &reference;
  double const *x; ///< positions
  double const *v; ///< velocities
  double *f;       ///< forces
};

inline Lanes<1> lanes_of(CellView const &cell) {
  return {cell.mesh, cell.reference, cell.pos[0].data(), cell.vel[0].data(), cell.force[0].data()};
}

/// CellBatch::lanes cells of one type in the lane-major layout of Lanes,
/// copied from their particle arrays into this thread's scratch (one batch
/// per thread at a time).
struct CellBatch {
  static constexpr int lanes = 8; ///< an AVX-512 vector of doubles
  /// Copies the positions, the velocities (when @p with_velocities) and the
  /// forces of @p cells (lanes of them, of one mesh and reference).
  CellBatch(CellView const *cells, bool with_velocities);
  /// Writes the forces back into the cells' arrays.
  void store_forces() const;

  CellView const *cells;
  Lanes<lanes> nodes;
};

inline CellBatch::CellBatch(CellView const *cells_, bool with_velocities)
    : cells(cells_), nodes{cells_[0].mesh, cells_[0].reference, nullptr, nullptr, nullptr} {
  thread_local aligned_vector<double> x, v, f;
  auto const n = 3 * lanes * static_cast<std::size_t>(nodes.mesh.n_nodes());
  auto const to_lanes = [&](aligned_vector<double> &out, auto CellView::*array) {
    if (out.size() < n)
      out.resize(n);
    std::array<double const *, lanes> from;
    for (int l = 0; l < lanes; ++l)
      from[l] = (cells[l].*array)[0].data();
    for (std::size_t j = 0; j < n / lanes; ++j) // one cache line of out at a time
      for (int l = 0; l < lanes; ++l)
        out[j * lanes + l] = from[l][j];
    return out.data();
  };
  nodes.x = to_lanes(x, &CellView::pos);
  nodes.v = with_velocities ? to_lanes(v, &CellView::vel) : nullptr;
  nodes.f = to_lanes(f, &CellView::force);
}

inline void CellBatch::store_forces() const {
  auto const n = 3 * static_cast<std::size_t>(nodes.mesh.n_nodes());
  std::array<double *, lanes> to;
  for (int l = 0; l < lanes; ++l)
    to[l] = cells[l].force[0].data();
  for (std::size_t j = 0; j < n; ++j)
    for (int l = 0; l < lanes; ++l)
      to[l][j] = nodes.f[j * lanes + l];
}

/// Node @p i of lane @p l of a lane-major array of L lanes.
template <int L = 1> inline V3 load(double const *x, int i, int l = 0) {
  return {x[3 * i * L + l], x[(3 * i + 1) * L + l], x[(3 * i + 2) * L + l]};
}

/// Stores the force @p f of role @p role of item @p k (of @p n) on lane @p l:
/// coordinate c at ((3 role + c) n + k) L + l, the layout add_shares() reads
/// (oif::Incidence).
template <int L> inline void store(double *out, int n, int role, int k, int l, V3 const &f) {
  out[((3 * role) * n + k) * L + l] = f.x;
  out[((3 * role + 1) * n + k) * L + l] = f.y;
  out[((3 * role + 2) * n + k) * L + l] = f.z;
}

/// Calls body(k, l) for every item k < @p n and lane l < L: vectorised over
/// the items for one cell, over the lanes for a batch (contiguous loads
/// instead of gathers). Each lane of a batch computes what one cell
/// computes, bit for bit: no item of one cell is left to the scalar
/// remainder of a vectorised loop, whose contractions into FMAs may differ
/// from the vector code's. The items after the last whole block of
/// item_block are computed as a block of the last item_block items
/// (some again, to the same values). The bodies are marked always_inline:
/// called from two loops, GCC would not inline them, and a loop that calls
/// its body is not vectorised (the shear cell's step took 69 instead of 43 µs).
constexpr int item_block = 16;
template <int L, typename Body> inline void for_items(int n, Body body) {
  if constexpr (L == 1) {
    int const whole = n - n % item_block;
#pragma omp simd
    for (int k = 0; k < whole; ++k)
      body(k, 0);
    if (whole == n)
      return;
#pragma omp simd
    for (int j = 0; j < item_block; ++j)
      body(std::max(n - item_block + j, 0), 0);
  } else {
    for (int k = 0; k < n; ++k) {
#pragma omp simd
      for (int l = 0; l < L; ++l)
        body(k, l);
    }
  }
}

/// Adds to each node its shares of @p out, the forces of the items laid
/// out as @p incidence says, in the order of a loop over the items (on each
/// lane of a batch).
template <int L>
inline void add_shares(oif::Incidence const &incidence, double const *out, int n_items,
                       double *force) {
  int const *begin = incidence.begin.data();
  int const *slot = incidence.slot.data();
  int const n_nodes = static_cast<int>(incidence.begin.size()) - 1;
  std::size_t const stride = static_cast<std::size_t>(n_items) * L;
  for (int i = 0; i < n_nodes; ++i) {
    double *const node = force + 3 * L * static_cast<std::size_t>(i);
    double f[3 * L]; // (unrolled into registers)
    for (int j = 0; j < 3 * L; ++j)
      f[j] = node[j];
    for (int s = begin[i]; s < begin[i + 1]; ++s) {
      double const *share = out + static_cast<std::size_t>(slot[s]) * L;
      for (int c = 0; c < 3; ++c)
        for (int l = 0; l < L; ++l)
          f[c * L + l] += share[c * stride + l];
    }
    for (int j = 0; j < 3 * L; ++j)
      node[j] = f[j];
  }
}

/// For every triangle t of the cell, with P_j its nodes, A its area, T its
/// centroid, m_j = T - P_j and N = (P1 - P0) x (P2 - P0) (outward, |N| = 2A):
///   espresso: F_j += alpha(A, t) / (|m_0|^2 + |m_1|^2 + |m_2|^2) m_j + beta N,
///   gradient: F_j += alpha(A, t) dA/dP_j + beta N.
/// The local-area, global-area and volume terms all have this form. A
/// triangle of zero area has no area gradient, and gets none of that part.
template <int L, AreaForces form, typename Alpha>
void add_triangle_forces(Lanes<L> const &cells, Alpha alpha, std::array<double, L> beta) {
  auto const &triangles = cells.mesh.triangles();
  double const *xs = cells.x;
  int const n = static_cast<int>(triangles.size());
  double *const out = item_forces(9 * L * static_cast<std::size_t>(n)); // f0, f1, f2 (x, y, z)
  oif::Triangle const *tri = triangles.data();
  for_items<L>(
      n, [&](int t, int l) __attribute__((always_inline)) {
        V3 const p0 = load<L>(xs, tri[t][0], l), p1 = load<L>(xs, tri[t][1], l),
                 p2 = load<L>(xs, tri[t][2], l);
        V3 const normal2 = cross(p1 - p0, p2 - p0);
        double const norm2 = std::sqrt(dot(normal2, normal2));
        double const area = 0.5 * norm2;
        V3 f0, f1, f2;
        if constexpr (form == AreaForces::espresso) {
          V3 const centroid = (1. / 3.) * (p0 + p1 + p2);
          V3 const m0 = centroid - p0, m1 = centroid - p1, m2 = centroid - p2;
          double const fac = alpha(area, t, l) / (dot(m0, m0) + dot(m1, m1) + dot(m2, m2));
          f0 = fac * m0, f1 = fac * m1, f2 = fac * m2;
        } else {
          double const fac = norm2 > 0. ? 0.5 * alpha(area, t, l) / norm2 : 0.;
          f0 = fac * cross(normal2, p2 - p1), f1 = fac * cross(normal2, p0 - p2),
          f2 = fac * cross(normal2, p1 - p0);
        }
        f0 = f0 + beta[l] * normal2, f1 = f1 + beta[l] * normal2, f2 = f2 + beta[l] * normal2;
        store<L>(out, n, 0, t, l, f0), store<L>(out, n, 1, t, l, f1), store<L>(out, n, 2, t, l, f2);
      });
  add_shares<L>(cells.mesh.triangle_incidence(), out, n, cells.f);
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
  void apply(CellView const &cell) const;
};

/// One pass over the triangles for each form with terms, with lane l's terms
/// from @p sums[l]. The forms with terms are those of the cell type, the same
/// on every lane.
template <int L> void apply_triangle_sums(Lanes<L> const &cells, TriangleSums const *sums) {
  double const *a0 = cells.reference.triangle_area.data();
  std::array<double, L> factor, local, beta; // the lanes' terms, captured by value
  if (sums[0].espresso.active) {
    for (int l = 0; l < L; ++l)
      factor[l] = sums[l].espresso.per_area, local[l] = sums[l].espresso.local,
      beta[l] = sums[l].espresso.beta;
    add_triangle_forces<L, AreaForces::espresso>(
        cells,
        [=](double area, int t, int l) { return factor[l] * area + local[l] * (area - a0[t]); },
        beta);
  }
  if (sums[0].gradient.active) {
    for (int l = 0; l < L; ++l)
      factor[l] = sums[l].gradient.constant, local[l] = sums[l].gradient.local,
      beta[l] = sums[l].gradient.beta;
    add_triangle_forces<L, AreaForces::gradient>(
        cells,
        [=](double area, int t, int l) { return factor[l] + local[l] * (area - a0[t]) / a0[t]; },
        beta);
  }
}

inline void TriangleSums::apply(CellView const &cell) const {
  apply_triangle_sums<1>(lanes_of(cell), this);
}

} // namespace cellflow::bonded
