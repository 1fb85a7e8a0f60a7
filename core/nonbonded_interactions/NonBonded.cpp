#include "nonbonded_interactions/NonBonded.hpp"

#include "communication/Communicator.hpp"
#include "nonbonded_interactions/VerletList.hpp"
#include "shapes/Shape.hpp"
#include "utils/errors.hpp"
#include "utils/parallel.hpp"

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
  m_pairs_valid = false;
}

void NonBondedInteractions::remove(int t1, int t2) {
  m_pairs.erase(key(t1, t2));
  m_pairs_valid = false;
}

void NonBondedInteractions::set_skin(double skin) {
  require(std::isfinite(skin), "cell_system", "skin", ">= 0 (or negative for the default)", skin);
  m_skin = skin;
  m_pairs_valid = false;
}

double NonBondedInteractions::skin() const {
  return m_skin >= 0. ? m_skin : 0.25 * max_pair_range();
}

void NonBondedInteractions::update_type_table(Particles const &p) const {
  int types = 0;
  for (int t : p.type)
    types = std::max(types, t + 1);
  for (auto const &c : m_constraints)
    types = std::max(types, c.particle_type + 1);
  m_table_types = types;
  m_table.assign(static_cast<std::size_t>(types) * types, nullptr);
  for (auto const &[k, ia] : m_pairs)
    if (k.second < types) {
      m_table[k.first * types + k.second] = &ia;
      m_table[k.second * types + k.first] = &ia;
    }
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
            Vector3d const dist = minimum_image(p.pos[i] - p.pos[j], box);
            if (dist.squaredNorm() < range2)
              f(i, j, dist);
          }
        }
  }
}

template <typename F>
void NonBondedInteractions::for_each_wall_contact(Particles const &p, Vector3d const &box,
                                                  char const *only, F f) const {
  for (int k = 0; k < static_cast<int>(m_constraints.size()); ++k) {
    auto const &shape = *m_constraints[k].shape;
    for (int i = 0; i < p.size(); ++i) {
      auto const *ia = table(p.type[i], m_constraints[k].particle_type);
      if (!ia || (only && !only[i]))
        continue;
      Vector3d normal;
      double const d = shape.distance_and_normal(fold(p.pos[i], box), normal) - ia->offset;
      if (d <= 0.)
        overlap("is inside constraint", p.id_of(i), p.cell[i], k, d);
      if (d < ia->cutoff)
        f(k, i, *ia, d, normal);
    }
  }
}

bool NonBondedInteractions::pair_list_is_current(Particles const &p) const {
  return m_pairs_valid && within_half_skin(p.pos, m_built_at, m_built_skin);
}

void NonBondedInteractions::build_pair_list(Particles const &p, Vector3d const &box) {
  int const n = p.size();
  m_built_skin = skin();
  m_first.assign(static_cast<std::size_t>(n) + 1, 0);
  std::vector<std::pair<int, int>> pairs;
  for_each_pair(p, box, max_pair_range() + m_built_skin, [&](int i, int j, Vector3d const &) {
    auto const *ia = table(p.type[i], p.type[j]);
    if (ia) {
      pairs.emplace_back(i, j);
      ++m_first[i + 1];
      ++m_first[j + 1];
    }
  });
  for (int i = 0; i < n; ++i)
    m_first[i + 1] += m_first[i];
  m_partners.resize(static_cast<std::size_t>(m_first[n]));
  std::vector<int> fill(m_first.begin(), m_first.end() - 1);
  for (auto const &[i, j] : pairs) {
    m_partners[fill[i]++] = j;
    m_partners[fill[j]++] = i;
  }
  // Partners in index order: the force sums then do not depend on where the
  // particles were when the list was built (a restarted run adds the same
  // numbers in the same order as an uninterrupted one).
  parallel_for(n, [&](int i) {
    std::sort(m_partners.begin() + m_first[i], m_partners.begin() + m_first[i + 1]);
  });
  m_built_at = p.pos;
  m_pairs_valid = true;
  ++m_builds;
}

void NonBondedInteractions::add_forces(Particles &p, Vector3d const &box, char const *only) {
  update_type_table(p);
  int const n = p.size();
  std::fill(m_constraint_forces.begin(), m_constraint_forces.end(), Vector3d::Zero());
  for_each_wall_contact(p, box, only,
                        [&](int k, int i, SoftSphere const &ia, double d, Vector3d const &normal) {
                          Vector3d const f = ia.force(d) * normal;
                          p.force[i] += f;
                          m_constraint_forces[k] -= f;
                        });
  if (max_pair_range() <= 0.)
    return;
  if (!pair_list_is_current(p))
    build_pair_list(p, box);
  // Each particle sums the forces of its own partners (no two threads write
  // to one particle); the pair force is antisymmetric to the last bit, since
  // x_i - x_j = -(x_j - x_i) exactly in floating point.
  int const overlapping = first_index(n, [&](int i) {
    if (only && !only[i])
      return false;
    Vector3d f = Vector3d::Zero();
    bool overlap = false;
    for (int e = m_first[i]; e < m_first[i + 1]; ++e) {
      int const j = m_partners[e];
      auto const *ia = table(p.type[i], p.type[j]);
      if (!ia)
        continue;
      Vector3d const dist = minimum_image(p.pos[i] - p.pos[j], box);
      double const range = ia->range();
      if (dist.squaredNorm() >= range * range)
        continue;
      double const r = dist.norm();
      double const d = r - ia->offset;
      if (d <= 0.) {
        overlap = true;
        continue;
      }
      f += ia->force(d) / r * dist;
    }
    p.force[i] += f;
    return overlap;
  });
  if (overlapping < n)
    for (int e = m_first[overlapping]; e < m_first[overlapping + 1]; ++e) {
      int const j = m_partners[e];
      Vector3d const dist = minimum_image(p.pos[overlapping] - p.pos[j], box);
      auto const *ia = table(p.type[overlapping], p.type[j]);
      double const d = ia ? dist.norm() - ia->offset : 1.;
      if (d <= 0.)
        overlap("overlaps particle", p.id_of(overlapping), p.cell[overlapping], p.id_of(j), d);
    }
}

void NonBondedInteractions::sum_constraint_forces(communication::Communicator const &comm) {
  if (!m_constraint_forces.empty())
    comm.sum(m_constraint_forces.front().data(), 3 * m_constraint_forces.size());
}

double NonBondedInteractions::energy(Particles const &p, Vector3d const &box) const {
  update_type_table(p);
  double energy = 0.;
  for_each_wall_contact(
      p, box, nullptr,
      [&](int, int, SoftSphere const &ia, double d, Vector3d const &) { energy += ia.energy(d); });
  double const range = max_pair_range();
  if (range > 0.)
    for_each_pair(p, box, range, [&](int i, int j, Vector3d const &dist) {
      auto const *ia = table(p.type[i], p.type[j]);
      double const r = dist.norm();
      if (ia && r < ia->range())
        energy += ia->energy(r - ia->offset);
    });
  return energy;
}

} // namespace cellflow::nonbonded
