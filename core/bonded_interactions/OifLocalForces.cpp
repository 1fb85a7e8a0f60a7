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
  // (lambda^0.5 + lambda^-2.5) / (lambda + lambda^-3) = lambda^0.5 (lambda^3 + 1) / (lambda^4 + 1):
  // one square root and one division in the edge loop
  double const l2 = lambda * lambda;
  return std::sqrt(lambda) * (l2 * lambda + 1.) / (l2 * l2 + 1.);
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
  Vector3d *force = cell.force;
  for (std::size_t k = 0; k < edges.size(); ++k) {
    auto const &e = edges[k];
    // copies, not references: the force stores below could alias them
    Vector3d const a = x[e.a], b = x[e.b], c = x[e.c], d = x[e.d];
    Vector3d const bc = b - c;
    double const length = bc.norm();
    double const inv_length = 1. / length;
    Vector3d fa = Vector3d::Zero(), fb = Vector3d::Zero(), fc = Vector3d::Zero(),
             fd = Vector3d::Zero();
    if (ks > 0. || kslin > 0.) {
      double const l0 = ref.edge_length[k];
      double const stiffness = ks > 0. ? ks * neo_hookean_kappa(length / l0) : kslin;
      Vector3d const f = (-stiffness * (length - l0) * inv_length) * bc;
      fb += f;
      fc -= f;
    }
    if (kb > 0.) {
      // n1 = (a - b) x (c - b) and n2 = (c - b) x (d - b), the triangle normals
      // of the angle, also give the gradient of phi
      Vector3d const cb = c - b;
      Vector3d const n1 = (a - b).cross(cb), n2 = cb.cross(d - b);
      double const fac = kb * (dihedral_angle(n1, n2, d - a) - ref.edge_angle[k]);
      double const g1 = fac / n1.squaredNorm(), g2 = fac / n2.squaredNorm();
      fa += (g1 * length) * n1;
      fd += (g2 * length) * n2;
      double const h1 = g1 * inv_length, h2 = g2 * inv_length;
      fb -= (h1 * bc.dot(a - c)) * n1 + (h2 * bc.dot(d - c)) * n2;
      fc -= (h1 * bc.dot(b - a)) * n1 + (h2 * bc.dot(b - d)) * n2;
    }
    if (kvisc > 0.) {
      Vector3d const f =
          (kvisc * bc.dot(cell.vel[e.c] - cell.vel[e.b]) * inv_length * inv_length) * bc;
      fb += f;
      fc -= f;
    }
    force[e.a] += fa;
    force[e.b] += fb;
    force[e.c] += fc;
    force[e.d] += fd;
  }
  if (kal > 0.) {
    // Equivalent to ESPResSo's three visits per triangle with a factor 1/3 each.
    auto const &triangles = cell.mesh.triangles();
    for (std::size_t t = 0; t < triangles.size(); ++t) {
      auto const &tr = triangles[t];
      Vector3d const p0 = x[tr[0]], p1 = x[tr[1]], p2 = x[tr[2]];
      Vector3d const centroid = (p0 + p1 + p2) / 3.;
      Vector3d const m0 = centroid - p0, m1 = centroid - p1, m2 = centroid - p2;
      double const fac = kal * (triangle_area(p0, p1, p2) - ref.triangle_area[t]) /
                         (m0.squaredNorm() + m1.squaredNorm() + m2.squaredNorm());
      force[tr[0]] += fac * m0;
      force[tr[1]] += fac * m1;
      force[tr[2]] += fac * m2;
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
