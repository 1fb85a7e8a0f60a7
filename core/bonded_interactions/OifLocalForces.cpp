#include "bonded_interactions/OifLocalForces.hpp"

#include "utils/errors.hpp"

#include <array>
#include <cmath>

namespace cellflow::bonded {

namespace {
void require_modulus(double value, char const *name) {
  require(std::isfinite(value) && value >= 0., "OifLocalForces", name, ">= 0 and finite", value);
}
} // namespace

OifLocalForces::OifLocalForces(double ks_, double kslin_, double kb_, double kal_, double kvisc_)
    : ks(ks_), kslin(kslin_), kb(kb_), kal(kal_), kvisc(kvisc_) {
  require_modulus(ks, "ks");
  require_modulus(kslin, "kslin");
  require_modulus(kb, "kb");
  require_modulus(kal, "kal");
  require_modulus(kvisc, "kvisc");
  require(!(ks > 0. && kslin > 0.), "OifLocalForces", "kslin",
          "0 when ks > 0 (neo-Hookean ks and linear kslin are alternatives)", kslin);
}

double OifLocalForces::neo_hookean_kappa(double lambda) {
  // lambda^-2.5 = 1/(lambda^2 sqrt(lambda)), lambda^-3 = 1/lambda^3: no pow() in the edge loop
  double const root = std::sqrt(lambda), l2 = lambda * lambda;
  return (root + 1. / (l2 * root)) / (lambda + 1. / (l2 * lambda));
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

void OifLocalForces::add_forces(CellView const &cell) const {
  auto const &edges = cell.mesh.edges();
  auto const &ref = cell.reference;
  Vector3d const *x = cell.pos;
  for (std::size_t k = 0; k < edges.size(); ++k) {
    auto const &e = edges[k];
    Vector3d const &a = x[e.a], &b = x[e.b], &c = x[e.c], &d = x[e.d];
    Vector3d const bc = b - c;
    double const length = bc.norm();
    if (ks > 0. || kslin > 0.) {
      double const l0 = ref.edge_length[k];
      double const stiffness = ks > 0. ? ks * neo_hookean_kappa(length / l0) : kslin;
      Vector3d const f = -stiffness * (length - l0) / length * bc;
      cell.force[e.b] += f;
      cell.force[e.c] -= f;
    }
    if (kb > 0.) {
      double const fac = kb * (dihedral_angle(a, b, c, d) - ref.edge_angle[k]);
      Vector3d const nc = (b - a).cross(c - a);
      Vector3d const nd = (c - d).cross(b - d);
      double const nc2 = nc.squaredNorm(), nd2 = nd.squaredNorm();
      cell.force[e.a] -= fac * length / nc2 * nc;
      cell.force[e.d] -= fac * length / nd2 * nd;
      cell.force[e.b] += fac / length * (bc.dot(a - c) / nc2 * nc + bc.dot(d - c) / nd2 * nd);
      cell.force[e.c] += fac / length * (bc.dot(b - a) / nc2 * nc + bc.dot(b - d) / nd2 * nd);
    }
    if (kvisc > 0.) {
      Vector3d const f = kvisc * bc.dot(cell.vel[e.c] - cell.vel[e.b]) / (length * length) * bc;
      cell.force[e.b] += f;
      cell.force[e.c] -= f;
    }
  }
  if (kal > 0.) {
    // Equivalent to ESPResSo's three visits per triangle with a factor 1/3 each.
    auto const &triangles = cell.mesh.triangles();
    for (std::size_t t = 0; t < triangles.size(); ++t) {
      auto const &tr = triangles[t];
      Vector3d const &p0 = x[tr[0]], &p1 = x[tr[1]], &p2 = x[tr[2]];
      Vector3d const centroid = (p0 + p1 + p2) / 3.;
      Vector3d const m0 = centroid - p0, m1 = centroid - p1, m2 = centroid - p2;
      double const fac = kal * (triangle_area(p0, p1, p2) - ref.triangle_area[t]) /
                         (m0.squaredNorm() + m1.squaredNorm() + m2.squaredNorm());
      cell.force[tr[0]] += fac * m0;
      cell.force[tr[1]] += fac * m1;
      cell.force[tr[2]] += fac * m2;
    }
  }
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
    energy += 0.5 * kal * da * da / a0;
  }
  return energy;
}

} // namespace cellflow::bonded
