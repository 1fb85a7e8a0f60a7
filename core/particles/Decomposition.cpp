#include "particles/Decomposition.hpp"

#include "communication/Communicator.hpp"
#include "utils/parallel.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace cellflow {

namespace {

/// The gap between the intervals [a_lo, a_hi] and [b_lo, b_hi] along an axis
/// of length @p length, over the periodic images of the first (0 if they overlap).
double gap(double a_lo, double a_hi, double b_lo, double b_hi, double length) {
  double best = INFINITY;
  for (int k = -1; k <= 1; ++k) {
    double const shift = k * length;
    best = std::min(best, std::max({0., b_lo - (a_hi + shift), (a_lo + shift) - b_hi}));
  }
  return best;
}

struct Box {
  Vector3d lo, hi;
  /// Whether @p other comes within @p distance along every axis (periodic in @p box).
  bool within(Box const &other, double distance, Vector3d const &box) const {
    for (int a = 0; a < 3; ++a)
      if (!(gap(lo[a], hi[a], other.lo[a], other.hi[a], box[a]) < distance))
        return false;
    return true;
  }
};

} // namespace

void Decomposition::distribute(Particles const &all, std::vector<oif::Cell> const &all_cells,
                               std::vector<Block> const &blocks, Vector3d const &box, double reach,
                               double halo, double margin) {
  auto const &comm = communication::Communicator::world();
  int const ranks = comm.size(), me = comm.rank();
  if (static_cast<int>(blocks.size()) != ranks || !(margin > 0.))
    throw std::logic_error("Decomposition::distribute: one block per rank and a margin > 0");
  int const n = all.size();
  // The units in id order: [first, first + count), cell or -1.
  struct Unit {
    int first, count, cell;
    Box bounds;     ///< of its particles, shifted with the centroid into the box
    Vector3d shift; ///< that shift
    int owner;
  };
  std::vector<Unit> units;
  for (int i = 0; i < n;) {
    int const c = all.cell[i];
    int const count = c >= 0 ? all_cells[c].type->mesh().n_nodes() : 1;
    units.push_back({i, count, c, {Vector3d::Zero(), Vector3d::Zero()}, Vector3d::Zero(), 0});
    i += count;
  }
  int const n_units = static_cast<int>(units.size());
  parallel_for(n_units, [&](int u) {
    Unit &unit = units[u];
    Vector3d lo = all.pos[unit.first], hi = lo, sum = Vector3d::Zero();
    for (int i = unit.first; i < unit.first + unit.count; ++i) {
      lo = lo.cwiseMin(all.pos[i]);
      hi = hi.cwiseMax(all.pos[i]);
      sum += all.pos[i];
    }
    Vector3d centroid = sum / unit.count;
    for (int a = 0; a < 3; ++a)
      unit.shift[a] = box[a] * std::floor(centroid[a] / box[a]);
    centroid -= unit.shift;
    unit.bounds = {lo - unit.shift, hi - unit.shift};
    // the block that holds the centroid (or, at a rounded edge, the nearest)
    double nearest = INFINITY;
    for (int r = 0; r < ranks; ++r) {
      double distance = 0.;
      for (int a = 0; a < 3; ++a)
        distance += std::max({0., blocks[r].lo[a] - centroid[a], centroid[a] - blocks[r].hi[a]});
      bool const inside = (centroid.array() >= blocks[r].lo.array()).all() &&
                          (centroid.array() < blocks[r].hi.array()).all();
      if (inside || distance < nearest) {
        unit.owner = r;
        nearest = inside ? -1. : distance;
      }
      if (inside)
        break;
    }
  });
  // A unit within the reach of another (plus the margin: both may move half
  // of it) may act on it: the other's owner holds it. The pairs are found in
  // bins by centroid, at least as wide as that plus the largest unit.
  double extent = 0.;
  for (auto const &unit : units)
    extent = std::max(extent, (unit.bounds.hi - unit.bounds.lo).maxCoeff());
  double const width = extent + reach + margin;
  std::array<int, 3> bins;
  for (int a = 0; a < 3; ++a)
    bins[a] = static_cast<int>(std::clamp(std::floor(box[a] / width), 1., 64.));
  auto const bin_of = [&](Unit const &unit, int a) {
    double const centre = 0.5 * (unit.bounds.lo[a] + unit.bounds.hi[a]); // (its centroid's box)
    double const folded = centre - box[a] * std::floor(centre / box[a]);
    return std::clamp(static_cast<int>(folded / box[a] * bins[a]), 0, bins[a] - 1);
  };
  auto const flat = [&](int x, int y, int z) { return (x * bins[1] + y) * bins[2] + z; };
  std::vector<std::vector<int>> in_bin(static_cast<std::size_t>(bins[0] * bins[1] * bins[2]));
  for (int u = 0; u < n_units; ++u)
    in_bin[flat(bin_of(units[u], 0), bin_of(units[u], 1), bin_of(units[u], 2))].push_back(u);
  std::array<std::vector<int>, 3> offsets; // neighbour bins without repeats
  for (int a = 0; a < 3; ++a)
    offsets[a] = bins[a] >= 3 ? std::vector<int>{-1, 0, 1}
                              : (bins[a] == 2 ? std::vector<int>{0, 1} : std::vector<int>{0});
  std::vector<std::vector<int>> near_owners(static_cast<std::size_t>(n_units));
  parallel_for(reach > 0. ? n_units : 0, [&](int u) {
    Unit const &unit = units[u];
    int const b[3] = {bin_of(unit, 0), bin_of(unit, 1), bin_of(unit, 2)};
    auto &owners = near_owners[u];
    for (int dx : offsets[0])
      for (int dy : offsets[1])
        for (int dz : offsets[2])
          for (int v : in_bin[flat((b[0] + dx + bins[0]) % bins[0], (b[1] + dy + bins[1]) % bins[1],
                                   (b[2] + dz + bins[2]) % bins[2])])
            if (units[v].owner != unit.owner &&
                unit.bounds.within(units[v].bounds, reach + margin, box))
              owners.push_back(units[v].owner);
    std::sort(owners.begin(), owners.end());
    owners.erase(std::unique(owners.begin(), owners.end()), owners.end());
  });
  // The owner and the owners of the units within reach hold a unit whole.
  // The other ranks whose block it comes within the halo of (plus half the
  // margin) hold the particles within that only, which may reach their
  // lattice nodes: no force term of theirs needs the rest of it.
  auto const whole = [&](int u, int r) {
    auto const &near = near_owners[u];
    return r == units[u].owner || std::binary_search(near.begin(), near.end(), r);
  };
  auto const in_halo = [&](Box const &b, int r) {
    return halo > 0. && b.within({blocks[r].lo, blocks[r].hi}, halo + 0.5 * margin, box);
  };
  // the store
  Particles &p = particles;
  p = Particles{};
  cells.clear();
  own_cell.clear();
  owner.clear();
  own.clear();
  m_holders_at.assign(1, 0);
  m_holders.clear();
  m_peer_of.assign(static_cast<std::size_t>(ranks), -1);
  m_peers.clear();
  std::vector<int> halo_ranks; // of one unit: the ranks that hold a part of it
  for (int u = 0; u < n_units; ++u) {
    Unit const &unit = units[u];
    bool const all_of_it = whole(u, me);
    if (!all_of_it && !in_halo(unit.bounds, me))
      continue;
    halo_ranks.clear();
    for (int r = 0; r < ranks; ++r)
      if (!whole(u, r) && in_halo(unit.bounds, r))
        halo_ranks.push_back(r);
    if (all_of_it && unit.cell >= 0) {
      cells.push_back({all_cells[unit.cell].type, p.size()});
      own_cell.push_back(unit.owner == me);
    }
    for (int i = unit.first; i < unit.first + unit.count; ++i) {
      Vector3d const x = all.pos[i] - unit.shift;
      Box const point{x, x};
      if (!all_of_it && !in_halo(point, me))
        continue;
      p.pos.push_back(all.pos[i]);
      p.vel.push_back(all.vel[i]);
      p.force.push_back(all.force[i]);
      p.ext_force.push_back(all.ext_force[i]);
      p.mass.push_back(all.mass[i]);
      p.type.push_back(all.type[i]);
      p.cell.push_back(all.cell[i]);
      p.fix.push_back(all.fix[i]);
      p.id.push_back(i);
      owner.push_back(unit.owner);
      own.push_back(unit.owner == me);
      // the ranks that hold this particle (in rank order)
      for (int r = 0, h = 0; r < ranks; ++r) {
        bool const part = h < static_cast<int>(halo_ranks.size()) && halo_ranks[h] == r;
        h += part;
        if (!(whole(u, r) || (part && in_halo(point, r))))
          continue;
        m_holders.push_back(r);
        if (r != me && m_peer_of[r] < 0) {
          m_peer_of[r] = static_cast<int>(m_peers.size());
          m_peers.push_back(r);
        }
      }
      m_holders_at.push_back(static_cast<int>(m_holders.size()));
    }
  }
  // the peers in rank order (the messages do not depend on it)
  std::sort(m_peers.begin(), m_peers.end());
  for (std::size_t k = 0; k < m_peers.size(); ++k)
    m_peer_of[m_peers[k]] = static_cast<int>(k);
  m_send.resize(m_peers.size());
  m_recv.resize(m_peers.size());
  m_owner_of.resize(static_cast<std::size_t>(n));
  for (auto const &unit : units)
    std::fill_n(m_owner_of.begin() + unit.first, unit.count, unit.owner);
  m_at = p.pos;
  m_everywhere = comm.min(p.size() == n ? 1 : 0) == 1;
  m_margin = margin;
  m_distributed = true;
  ++m_distributions;
}

bool Decomposition::moved_too_far() const {
  double const *x = particles.pos.empty() ? nullptr : particles.pos.front().data();
  double const *x0 = m_at.empty() ? nullptr : m_at.front().data();
  double const half = 0.5 * m_margin;
  return any_simd(3 * static_cast<std::ptrdiff_t>(m_at.size()),
                  [=](std::ptrdiff_t k) { return !(std::abs(x[k] - x0[k]) <= half); });
}

void Decomposition::share(Vector3d *data, int n, int const *item_owner, int const *particle) const {
  if (m_peers.empty())
    return;
  int const me = communication::Communicator::world().rank();
  std::size_t const peers = m_peers.size();
  m_cursor.assign(peers, 0);
  for (auto &message : m_send)
    message.clear();
  for (int k = 0; k < n; ++k) {
    int const o = item_owner[k];
    if (o != me) {
      int const q = m_peer_of[o];
      if (q < 0) { // a bug: the ranks would wait for each other for ever
        std::fprintf(stderr,
                     "Decomposition::share: rank %d: particle %d is rank %d's, which does "
                     "not hold it\n",
                     me, particles.id[particle ? particle[k] : k], o);
        communication::Communicator::world().abort(70);
      }
      m_cursor[q] += 3;
      continue;
    }
    int const i = particle ? particle[k] : k;
    for (int h = m_holders_at[i]; h < m_holders_at[i + 1]; ++h)
      if (int const r = m_holders[h]; r != me)
        m_send[m_peer_of[r]].insert(m_send[m_peer_of[r]].end(), data[k].data(), data[k].data() + 3);
  }
  for (std::size_t q = 0; q < peers; ++q)
    m_recv[q].resize(static_cast<std::size_t>(m_cursor[q]));
  communication::Communicator::world().exchange_with(m_peers, m_send, m_recv);
  std::fill(m_cursor.begin(), m_cursor.end(), 0);
  for (int k = 0; k < n; ++k)
    if (int const o = item_owner[k]; o != me) {
      int const q = m_peer_of[o];
      double const *v = m_recv[q].data() + m_cursor[q];
      data[k] = Vector3d(v[0], v[1], v[2]);
      m_cursor[q] += 3;
    }
}

void Decomposition::collect(Particles &all) const {
  auto const &p = particles;
  for (int i = 0; i < p.size(); ++i)
    if (own[i]) {
      int const g = p.id[i];
      all.pos[g] = p.pos[i];
      all.vel[g] = p.vel[i];
      all.force[g] = p.force[i];
    }
  auto const &comm = communication::Communicator::world();
  auto const items = all.pos.size();
  comm.share_owned(all.pos.data(), items, m_owner_of.data());
  comm.share_owned(all.vel.data(), items, m_owner_of.data());
  comm.share_owned(all.force.data(), items, m_owner_of.data());
}

} // namespace cellflow
