#include "bonded_interactions/OifLocalForces.hpp"

#include "bonded_interactions/kernels.hpp"

#include "utils/errors.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace cellflow::bonded {

namespace {
void require_modulus(double value, char const *name) {
  require(std::isfinite(value) && value >= 0., "OifLocalForces", name, ">= 0 and finite", value);
}
} // namespace

OifLocalForces::OifLocalForces(double ks_, double kslin_, double kb_, double kal_, double kvisc_,
                               AreaForces area_forces_)
    : ks(ks_), kslin(kslin_), kb(kb_), kal(kal_), kvisc(kvisc_), area_forces(area_forces_) {
  require_modulus(ks, "ks");
  require_modulus(kslin, "kslin");
  require_modulus(kb, "kb");
  require_modulus(kal, "kal");
  require_modulus(kvisc, "kvisc");
  require(!(ks > 0. && kslin > 0.), "OifLocalForces", "kslin",
          "0 when ks > 0 (neo-Hookean ks and linear kslin are alternatives)", kslin);
}

double OifLocalForces::neo_hookean_energy(double lambda) {
  // 8-point Gauss-Legendre on [1, lambda]: the integrand is smooth, the error is
  // far below round-off for the strains a membrane survives.
  static constexpr std::array<double, 4> x{0.1834346424956498, 0.5255324099163290,
                                           0.7966664774136267, 0.9602898564975363};
  static constexpr std::array<double, 4> w{0.3626837833783620, 0.3137066458778873,
                                           0.2223810344533745, 0.1012285362903763};
  double const half = 0.5 * (lambda - 1.), mid = 0.5 * (lambda + 1.);
  double sum = 0.;
  for (int k = 0; k < 4; ++k)
    for (double s : {mid - half * x[k], mid + half * x[k]})
      sum += w[k] * neo_hookean_kappa(s) * (s - 1.);
  return half * sum;
}

namespace {
/// Per lane: @p c ? @p a : @p b (a select that GCC vectorises).
inline V3 select(bool c, V3 const &a, V3 const &b) {
  return {c ? a.x : b.x, c ? a.y : b.y, c ? a.z : b.z};
}

/// Stretching, bending and membrane viscosity, edge by edge (Visc: kvisc > 0),
/// on one cell (L = 1) or a batch.
template <int L, bool Visc>
void add_edge_forces(OifLocalForces const &moduli, Lanes<L> const &cells) {
  auto const &edges = cells.mesh.edges();
  auto const &ref = cells.reference;
  double const *xs = cells.x, *vs = cells.v;
  double const *l0s = ref.edge_length.data(), *phi0s = ref.edge_angle.data();
  // the moduli as locals: the stores cannot alias them
  double const ks_ = moduli.ks, kslin_ = moduli.kslin, kb_ = moduli.kb, kvisc_ = moduli.kvisc;
  V3 const zero{0., 0., 0.};
  int const n = static_cast<int>(edges.size());
  double *const out = item_forces(12 * L * static_cast<std::size_t>(n)); // fa, fb, fc, fd
  oif::Edge const *edge = edges.data();
  // Every term is computed on every lane and switched off by a select on a
  // lane's own value: GCC vectorises no select on a loop-invariant flag,
  // and a select around arithmetic only without -ftrapping-math (see
  // CMakeLists.txt).
  for_items<L>(
      n, [&](int k, int l) __attribute__((always_inline)) {
        oif::Edge const e = edge[k];
        V3 const a = load<L>(xs, e.a, l), b = load<L>(xs, e.b, l), c = load<L>(xs, e.c, l),
                 d = load<L>(xs, e.d, l);
        V3 const bc = b - c;
        double const length = std::sqrt(dot(bc, bc));
        double const inv_length = 1. / length;
        // stretching: F_b = -(ks kappa(L/L0) or kslin) (L - L0) (b - c)/L (one
        // of ks and kslin is 0; both are when the term is off)
        double const l0 = l0s[k];
        double const stiffness = ks_ * OifLocalForces::neo_hookean_kappa(length / l0) + kslin_;
        double const s_on = -stiffness * (length - l0) * inv_length;
        double const s = stiffness != 0. ? s_on : 0.;
        // bending: n1 = (a - b) x (c - b) and n2 = (c - b) x (d - b), the
        // triangle normals of the angle, also give the gradient of phi
        V3 const cb = c - b;
        V3 const n1 = cross(a - b, cb), n2 = cross(cb, d - b);
        V3 const n12 = cross(n1, n2);
        double const theta = atan2_upper(std::sqrt(dot(n12, n12)), dot(n1, n2));
        double const phi = dot(n1, d - a) < 0. ? pi + theta : pi - theta; // dihedral_angle()
        double const fac = kb_ * (phi - phi0s[k]);
        bool const bend = fac != 0.; // off: no bending forces, even on a zero-area triangle
        double const g1 = fac / dot(n1, n1), g2 = fac / dot(n2, n2);
        double const h1 = g1 * inv_length, h2 = g2 * inv_length;
        // membrane viscosity: F_b = kvisc [(b - c).(v_c - v_b)/L^2] (b - c)
        double v = 0.;
        if constexpr (Visc)
          v = kvisc_ * dot(bc, load<L>(vs, e.c, l) - load<L>(vs, e.b, l)) * inv_length * inv_length;
        V3 const fa = select(bend, (g1 * length) * n1, zero);
        V3 const fd = select(bend, (g2 * length) * n2, zero);
        V3 const fb_bend =
            select(bend, (h1 * dot(bc, a - c)) * n1 + (h2 * dot(bc, d - c)) * n2, zero);
        V3 const fc_bend =
            select(bend, (h1 * dot(bc, b - a)) * n1 + (h2 * dot(bc, b - d)) * n2, zero);
        V3 const pair = (s + v) * bc;
        store<L>(out, n, 0, k, l, fa), store<L>(out, n, 1, k, l, pair - fb_bend);
        store<L>(out, n, 2, k, l, zero - pair - fc_bend), store<L>(out, n, 3, k, l, fd);
      });
  add_shares<L>(cells.mesh.edge_incidence(), out, n, cells.f);
}

template <int L>
void add_local_forces(OifLocalForces const &ia, Lanes<L> const &cells, TriangleSums *triangles) {
  if (ia.ks > 0. || ia.kslin > 0. || ia.kb > 0. || ia.kvisc > 0.) {
    if (ia.kvisc > 0.)
      add_edge_forces<L, true>(ia, cells);
    else
      add_edge_forces<L, false>(ia, cells);
  }
  // local area: ESPResSo's three visits per triangle (a factor 1/3 each) as one
  if (ia.kal > 0.)
    for (int l = 0; l < L; ++l)
      triangles[l].of(ia.area_forces).local +=
          ia.area_forces == AreaForces::espresso ? ia.kal : -0.5 * ia.kal;
}
} // namespace

void OifLocalForces::add_forces(CellView const &cell, TriangleSums &triangles) const {
  add_local_forces(*this, lanes_of(cell), &triangles);
}

void OifLocalForces::add_forces(CellBatch const &batch, TriangleSums *triangles) const {
  add_local_forces(*this, batch.nodes, triangles);
}

void OifLocalForces::add_forces(CellView const &cell) const {
  TriangleSums triangles;
  add_forces(cell, triangles);
  triangles.apply(cell);
}

double OifLocalForces::energy(CellView const &cell) const {
  auto const &edges = cell.mesh.edges();
  auto const &ref = cell.reference;
  Vector3d const *x = cell.pos;
  double energy = 0.;
  for (std::size_t k = 0; k < edges.size(); ++k) {
    auto const &e = edges[k];
    double const l0 = ref.edge_length[k];
    double const length = (x[e.b] - x[e.c]).norm();
    if (ks > 0.)
      energy += ks * l0 * l0 * neo_hookean_energy(length / l0);
    energy += 0.5 * kslin * (length - l0) * (length - l0);
    double const dphi = dihedral_angle(x[e.a], x[e.b], x[e.c], x[e.d]) - ref.edge_angle[k];
    energy += 0.5 * kb * dphi * dphi;
  }
  auto const &triangles = cell.mesh.triangles();
  for (std::size_t t = 0; t < triangles.size() && kal > 0.; ++t) {
    auto const &tr = triangles[t];
    double const a0 = ref.triangle_area[t];
    double const da = triangle_area(x[tr[0]], x[tr[1]], x[tr[2]]) - a0;
    energy += (area_forces == AreaForces::gradient ? 0.25 : 0.5) * kal * da * da / a0;
  }
  return energy;
}

} // namespace cellflow::bonded
