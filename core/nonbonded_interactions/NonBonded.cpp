#include "nonbonded_interactions/NonBonded.hpp"

#include "shapes/Shape.hpp"
#include "utils/errors.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

namespace cellflow::nonbonded {

namespace {
Vector3d fold(Vector3d const &x, Vector3d const &box) {
  Vector3d f;
  for (int d = 0; d < 3; ++d) {
    f[d] = x[d] - box[d] * std::floor(x[d] / box[d]);
    if (!(f[d] >= 0. && f[d] < box[d])) // rounding at the edges
      f[d] = 0.;
  }
  return f;
}

/// Outward unit normal of a shape at @p x: the central-difference gradient of
/// its signed distance (exact for planes, spheres and cylinders up to round-off).
Vector3d surface_normal(shapes::Shape const &shape, Vector3d const &x, double h) {
  Vector3d g;
  for (int d = 0; d < 3; ++d) {
    Vector3d dx = Vector3d::Zero();
    dx[d] = h;
    g[d] = shape.distance(x + dx) - shape.distance(x - dx);
  }
  double const norm = g.norm();
  return norm > 0. ? Vector3d(g / norm) : Vector3d::Zero();
}

[[noreturn]] void overlap(char const *what, int i, int cell, int other, double d) {
  std::ostringstream msg;
  msg << "particle " << i << " (cell " << cell << ") " << what << " " << other
      << " (surface distance " << d
      << "): the soft-sphere repulsion did not hold it off; reduce the time step or "
         "strengthen the repulsion";
  throw SimulationError(msg.str());
}
} // namespace

void NonBondedInteractions::set_soft_sphere(int t1, int t2, SoftSphere const &ia) {
  require(t1 >= 0 && t2 >= 0, "non_bonded_inter", "types", "two types >= 0", std::min(t1, t2));
  m_pairs.insert_or_assign(key(t1, t2), ia);
}

void NonBondedInteractions::remove(int t1, int t2) {
  m_pairs.erase(key(t1, t2));
}

std::optional<SoftSphere> NonBondedInteractions::soft_sphere(int t1, int t2) const {
  auto const *ia = find(t1, t2);
  return ia ? std::optional<SoftSphere>(*ia) : std::nullopt;
}

SoftSphere const *NonBondedInteractions::find(int t1, int t2) const {
  auto const it = m_pairs.find(key(t1, t2));
  return it == m_pairs.end() ? nullptr : &it->second;
}

int NonBondedInteractions::add_constraint(std::shared_ptr<shapes::Shape const> shape, int type) {
  require(static_cast<bool>(shape), "constraints.add", "shape", "a shape", "None");
  require(type >= 0, "constraints.add", "particle_type", ">= 0", type);
  m_constraints.push_back({std::move(shape), type});
  m_constraint_forces.emplace_back(Vector3d::Zero());
  return static_cast<int>(m_constraints.size()) - 1;
}

double NonBondedInteractions::max_pair_range() const {
  double range = 0.;
  for (auto const &entry : m_pairs)
    range = std::max(range, entry.second.range());
  return range;
}

template <typename F>
void NonBondedInteractions::for_each_pair(Particles const &p, Vector3d const &box, double range,
                                          F f) const {
  int const n = p.size();
  // Cells at least `range` wide, but not many more cells than particles (a
  // 200 um box with 1 um cells would otherwise be 8 million mostly empty cells).
  std::array<int, 3> nc;
  for (int d = 0; d < 3; ++d)
    nc[d] = static_cast<int>(std::clamp(std::floor(box[d] / range), 1., 1024.));
  double const excess = static_cast<double>(nc[0]) * nc[1] * nc[2] / (2. * n + 27.);
  if (excess > 1.)
    for (int d = 0; d < 3; ++d)
      nc[d] = std::max(1, static_cast<int>(nc[d] / std::cbrt(excess)));
  auto cell_of = [&](Vector3d const &x) {
    Vector3d const u = fold(x, box);
    std::array<int, 3> c;
    for (int d = 0; d < 3; ++d)
      c[d] = std::clamp(static_cast<int>(u[d] / box[d] * nc[d]), 0, nc[d] - 1);
    return c;
  };
  auto flat = [&](int x, int y, int z) { return (x * nc[1] + y) * nc[2] + z; };
  // counting sort of the particles into the cells
  int const ncells = nc[0] * nc[1] * nc[2];
  m_cell_start.assign(ncells + 1, 0);
  m_cell_coords.resize(n);
  for (int i = 0; i < n; ++i) {
    m_cell_coords[i] = cell_of(p.pos[i]);
    auto const &c = m_cell_coords[i];
    ++m_cell_start[flat(c[0], c[1], c[2]) + 1];
  }
  for (int c = 0; c < ncells; ++c)
    m_cell_start[c + 1] += m_cell_start[c];
  m_cell_particles.resize(n);
  m_cell_fill.assign(m_cell_start.begin(), m_cell_start.end() - 1);
  for (int i = 0; i < n; ++i) {
    auto const &c = m_cell_coords[i];
    m_cell_particles[m_cell_fill[flat(c[0], c[1], c[2])]++] = i;
  }
  // Neighbour offsets without repeats: {-1, 0, 1}, or {0, 1} / {0} for 2 / 1 cells.
  std::array<std::vector<int>, 3> offsets;
  for (int d = 0; d < 3; ++d)
    offsets[d] = nc[d] >= 3 ? std::vector<int>{-1, 0, 1}
                            : (nc[d] == 2 ? std::vector<int>{0, 1} : std::vector<int>{0});

  double const range2 = range * range;
  for (int i = 0; i < n; ++i) {
    auto const &ci = m_cell_coords[i];
    for (int dx : offsets[0])
      for (int dy : offsets[1])
        for (int dz : offsets[2]) {
          int const c = flat((ci[0] + dx + nc[0]) % nc[0], (ci[1] + dy + nc[1]) % nc[1],
                             (ci[2] + dz + nc[2]) % nc[2]);
          for (int b = m_cell_start[c]; b < m_cell_start[c + 1]; ++b) {
            int const j = m_cell_particles[b];
            if (j <= i || (p.cell[i] >= 0 && p.cell[i] == p.cell[j]))
              continue;
            Vector3d dist = p.pos[i] - p.pos[j];
            for (int d = 0; d < 3; ++d)
              dist[d] -= box[d] * std::round(dist[d] / box[d]);
            if (dist.squaredNorm() < range2)
              f(i, j, dist);
          }
        }
  }
}

template <typename F>
void NonBondedInteractions::for_each_wall_contact(Particles const &p, Vector3d const &box,
                                                  F f) const {
  double const h = 1e-7 * box.maxCoeff();
  for (int k = 0; k < static_cast<int>(m_constraints.size()); ++k) {
    auto const &shape = *m_constraints[k].shape;
    for (int i = 0; i < p.size(); ++i) {
      auto const *ia = find(p.type[i], m_constraints[k].particle_type);
      if (!ia)
        continue;
      Vector3d const x = fold(p.pos[i], box);
      double const d = shape.distance(x) - ia->offset;
      if (d <= 0.)
        overlap("is inside constraint", i, p.cell[i], k, d);
      if (d < ia->cutoff)
        f(k, i, *ia, d, surface_normal(shape, x, h));
    }
  }
}

void NonBondedInteractions::add_forces(Particles &p, Vector3d const &box) {
  std::fill(m_constraint_forces.begin(), m_constraint_forces.end(), Vector3d::Zero());
  for_each_wall_contact(p, box,
                        [&](int k, int i, SoftSphere const &ia, double d, Vector3d const &n) {
                          Vector3d const f = ia.force(d) * n;
                          p.force[i] += f;
                          m_constraint_forces[k] -= f;
                        });
  double const range = max_pair_range();
  if (range <= 0.)
    return;
  for_each_pair(p, box, range, [&](int i, int j, Vector3d const &dist) {
    auto const *ia = find(p.type[i], p.type[j]);
    if (!ia)
      return;
    double const r = dist.norm();
    if (r >= ia->range())
      return;
    double const d = r - ia->offset;
    if (d <= 0.)
      overlap("overlaps particle", i, p.cell[i], j, d);
    Vector3d const f = ia->force(d) / r * dist;
    p.force[i] += f;
    p.force[j] -= f;
  });
}

double NonBondedInteractions::energy(Particles const &p, Vector3d const &box) const {
  double energy = 0.;
  for_each_wall_contact(p, box, [&](int, int, SoftSphere const &ia, double d, Vector3d const &) {
    energy += ia.energy(d);
  });
  double const range = max_pair_range();
  if (range > 0.)
    for_each_pair(p, box, range, [&](int i, int j, Vector3d const &dist) {
      auto const *ia = find(p.type[i], p.type[j]);
      double const r = dist.norm();
      if (ia && r < ia->range())
        energy += ia->energy(r - ia->offset);
    });
  return energy;
}

} // namespace cellflow::nonbonded
