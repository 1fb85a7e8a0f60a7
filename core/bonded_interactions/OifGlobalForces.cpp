#include "bonded_interactions/OifGlobalForces.hpp"

#include "bonded_interactions/kernels.hpp"

#include "utils/errors.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace cellflow::bonded {

OifGlobalForces::OifGlobalForces(double kag_, double kv_, AreaForces area_forces_)
    : kag(kag_), kv(kv_), area_forces(area_forces_) {
  require(std::isfinite(kag) && kag >= 0., "OifGlobalForces", "kag", ">= 0 and finite", kag);
  require(std::isfinite(kv) && kv >= 0., "OifGlobalForces", "kv", ">= 0 and finite", kv);
}

namespace {
/// S and V of each lane's cell. Each triangle's area and volume come from
/// for_items() (bit for bit the same on one cell and on a batch), and are
/// summed in one order that both forms follow: triangle t goes to partial sum
/// t % item_block, and the partial sums are added in turn.
template <int L> void surface_volume(Lanes<L> const &cells, SurfaceVolume *sv) {
  auto const &triangles = cells.mesh.triangles();
  double const *xs = cells.x;
  oif::Triangle const *tri = triangles.data();
  int const n = static_cast<int>(triangles.size());
  double *const terms = item_forces(2 * L * static_cast<std::size_t>(n)); // area, volume
  for_items<L>(
      n, [&](int t, int l) __attribute__((always_inline)) {
        V3 const p0 = load<L>(xs, tri[t][0], l), p1 = load<L>(xs, tri[t][1], l),
                 p2 = load<L>(xs, tri[t][2], l);
        V3 const normal2 = cross(p1 - p0, p2 - p0);
        terms[t * L + l] = 0.5 * std::sqrt(dot(normal2, normal2));
        terms[(n + t) * L + l] = dot(p0, cross(p1, p2)) / 6.;
      });
  double partial[2 * item_block * L] = {}; // surface, volume
  for (int b = 0; b < n; b += item_block) {
    int const m = std::min(item_block, n - b) * L; // triangles b, b + 1, ... on all lanes
    double const *s = terms + b * L, *v = terms + (n + b) * L;
    for (int j = 0; j < m; ++j)
      partial[j] += s[j], partial[item_block * L + j] += v[j];
  }
  for (int l = 0; l < L; ++l) {
    sv[l] = {};
    for (int j = 0; j < item_block; ++j)
      sv[l].surface += partial[j * L + l], sv[l].volume += partial[(item_block + j) * L + l];
  }
}

void add_global_forces(OifGlobalForces const &ia, MeshReference const &ref, SurfaceVolume const &sv,
                       TriangleSums &triangles) {
  double const area_strain = (sv.surface - ref.surface) / ref.surface;
  double const volume_strain = (sv.volume - ref.volume) / ref.volume;
  // global area: kag A_t strain m_j / sum |m|^2, or -(kag/2) strain dA_t/dP_j;
  // volume: kv strain A_t n_in / 3 with n_in = -N / (2 A_t)
  TriangleTerms &terms = triangles.of(ia.area_forces);
  if (ia.area_forces == AreaForces::espresso)
    terms.per_area += ia.kag * area_strain;
  else
    terms.constant += -0.5 * ia.kag * area_strain;
  terms.beta += -ia.kv * volume_strain / 6.;
}
} // namespace

SurfaceVolume surface_volume(CellView const &cell) {
  SurfaceVolume sv;
  surface_volume(lanes_of(cell), &sv);
  return sv;
}

void OifGlobalForces::add_forces(CellView const &cell, TriangleSums &triangles) const {
  if (kag == 0. && kv == 0.)
    return;
  add_global_forces(*this, cell.reference, surface_volume(cell), triangles);
}

void OifGlobalForces::add_forces(CellBatch const &batch, TriangleSums *triangles) const {
  if (kag == 0. && kv == 0.)
    return;
  std::array<SurfaceVolume, CellBatch::lanes> sv;
  surface_volume(batch.nodes, sv.data());
  for (int l = 0; l < CellBatch::lanes; ++l)
    add_global_forces(*this, batch.nodes.reference, sv[l], triangles[l]);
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
