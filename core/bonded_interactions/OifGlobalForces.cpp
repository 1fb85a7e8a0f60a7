#include "bonded_interactions/OifGlobalForces.hpp"

#include "utils/errors.hpp"

#include <cmath>

namespace cellflow::bonded {

OifGlobalForces::OifGlobalForces(double kag_, double kv_) : kag(kag_), kv(kv_) {
  require(std::isfinite(kag) && kag >= 0., "OifGlobalForces", "kag", ">= 0 and finite", kag);
  require(std::isfinite(kv) && kv >= 0., "OifGlobalForces", "kv", ">= 0 and finite", kv);
}

SurfaceVolume surface_volume(CellView const &cell) {
  SurfaceVolume sv;
  Vector3d const *x = cell.pos;
  for (auto const &t : cell.mesh.triangles()) {
    sv.surface += triangle_area(x[t[0]], x[t[1]], x[t[2]]);
    sv.volume += x[t[0]].dot(x[t[1]].cross(x[t[2]])) / 6.;
  }
  return sv;
}

void OifGlobalForces::add_forces(CellView const &cell) const {
  if (kag == 0. && kv == 0.)
    return;
  auto const sv = surface_volume(cell);
  double const area_strain = (sv.surface - cell.reference.surface) / cell.reference.surface;
  double const volume_strain = (sv.volume - cell.reference.volume) / cell.reference.volume;
  Vector3d const *x = cell.pos;
  for (auto const &t : cell.mesh.triangles()) {
    Vector3d const p0 = x[t[0]], p1 = x[t[1]], p2 = x[t[2]]; // copies: no alias with force
    Vector3d const normal2 = (p1 - p0).cross(p2 - p0);       // outward, |normal2| = 2 A_t
    double const area = 0.5 * normal2.norm();
    Vector3d const centroid = (p0 + p1 + p2) / 3.;
    Vector3d const m0 = centroid - p0, m1 = centroid - p1, m2 = centroid - p2;
    double const fac =
        kag * area * area_strain / (m0.squaredNorm() + m1.squaredNorm() + m2.squaredNorm());
    // kv strain A_t n_in / 3 with n_in = -normal2 / (2 A_t)
    Vector3d const fv = -kv * volume_strain / 6. * normal2;
    cell.force[t[0]] += fac * m0 + fv;
    cell.force[t[1]] += fac * m1 + fv;
    cell.force[t[2]] += fac * m2 + fv;
  }
}

double OifGlobalForces::energy(CellView const &cell) const {
  auto const sv = surface_volume(cell);
  double const ds = sv.surface - cell.reference.surface;
  double const dv = sv.volume - cell.reference.volume;
  return 0.5 * kag * ds * ds / cell.reference.surface + 0.5 * kv * dv * dv / cell.reference.volume;
}

} // namespace cellflow::bonded
