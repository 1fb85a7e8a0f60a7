#include "bonded_interactions/OifGlobalForces.hpp"

#include "bonded_interactions/kernels.hpp"

#include "utils/errors.hpp"

#include <cmath>

namespace cellflow::bonded {

OifGlobalForces::OifGlobalForces(double kag_, double kv_, AreaForces area_forces_)
    : kag(kag_), kv(kv_), area_forces(area_forces_) {
  require(std::isfinite(kag) && kag >= 0., "OifGlobalForces", "kag", ">= 0 and finite", kag);
  require(std::isfinite(kv) && kv >= 0., "OifGlobalForces", "kv", ">= 0 and finite", kv);
}

SurfaceVolume surface_volume(CellView const &cell) {
  auto const &triangles = cell.mesh.triangles();
  double const *xs = cell.pos[0].data();
  int const n = static_cast<int>(triangles.size());
  double surface = 0., volume = 0.;
#pragma omp simd reduction(+ : surface, volume)
  for (int t = 0; t < n; ++t) {
    V3 const p0 = load(xs, triangles[t][0]), p1 = load(xs, triangles[t][1]),
             p2 = load(xs, triangles[t][2]);
    V3 const normal2 = cross(p1 - p0, p2 - p0);
    surface += 0.5 * std::sqrt(dot(normal2, normal2));
    volume += dot(p0, cross(p1, p2)) / 6.;
  }
  return {surface, volume};
}

void OifGlobalForces::add_forces(CellView const &cell, TriangleSums &triangles) const {
  if (kag == 0. && kv == 0.)
    return;
  auto const sv = surface_volume(cell);
  double const area_strain = (sv.surface - cell.reference.surface) / cell.reference.surface;
  double const volume_strain = (sv.volume - cell.reference.volume) / cell.reference.volume;
  // global area: kag A_t strain m_j / sum |m|^2, or -(kag/2) strain dA_t/dP_j;
  // volume: kv strain A_t n_in / 3 with n_in = -N / (2 A_t)
  TriangleTerms &terms = triangles.of(area_forces);
  if (area_forces == AreaForces::espresso)
    terms.per_area += kag * area_strain;
  else
    terms.constant += -0.5 * kag * area_strain;
  terms.beta += -kv * volume_strain / 6.;
}

void OifGlobalForces::add_forces(CellBatch const &batch, TriangleSums *triangles) const {
  // S and V by each cell's own sum, bit for bit those of one cell
  for (int l = 0; l < CellBatch::lanes; ++l)
    add_forces(batch.cells[l], triangles[l]);
}

void OifGlobalForces::add_forces(CellView const &cell) const {
  TriangleSums triangles;
  add_forces(cell, triangles);
  triangles.apply(cell);
}

double OifGlobalForces::energy(CellView const &cell) const {
  auto const sv = surface_volume(cell);
  double const ds = sv.surface - cell.reference.surface;
  double const dv = sv.volume - cell.reference.volume;
  double const area_factor = area_forces == AreaForces::gradient ? 0.25 : 0.5;
  return area_factor * kag * ds * ds / cell.reference.surface +
         0.5 * kv * dv * dv / cell.reference.volume;
}

} // namespace cellflow::bonded
