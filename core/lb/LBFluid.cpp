#include "lb/LBFluid.hpp"

#include "communication/Communicator.hpp"

#include "shapes/Shape.hpp"
#include "utils/errors.hpp"
#include "utils/parallel.hpp"

#include <omp.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <sstream>
#include <type_traits>
#include <utility>

namespace cellflow::lb {

using d3q19::c;
using d3q19::opposite;
using d3q19::Q;
using d3q19::w;

namespace {

/// Four doubles as one vector register (GCC's vector extension): the rows of
/// the coupling's slot arrays (32-byte aligned: cache-aligned arrays, rows of 4).
typedef double Row4 __attribute__((vector_size(32)));
/// The 8 nodes of a coupling stencil as the lanes of one vector each: their
/// weights, lattice indices, and a lane mask (-1 or 0) of the same width.
typedef double Lanes8 __attribute__((vector_size(64)));
typedef std::int32_t Index8 __attribute__((vector_size(32)));
typedef std::int64_t Mask8 __attribute__((vector_size(64)));

/// The image in [0, n) of the whole number @p f (a node index along an axis
/// of n nodes), for any finite f.
inline int periodic_image(double f, int n) {
  if (f >= 0. && f < n) // inside the box, as nearly every particle: no division
    return static_cast<int>(f);
  int const b = static_cast<int>(f - n * std::floor(f / n));
  return b < 0 || b >= n ? 0 : b; // rounding of far images
}

/// ESPResSo rejects boundary velocities above this (lattice units).
constexpr double max_wall_velocity_lu = 0.2;
constexpr double infinity = std::numeric_limits<double>::infinity();

int box_nodes(double box, double agrid, char const *axis) {
  double const ratio = box / agrid;
  long const n = std::lround(ratio);
  std::ostringstream allowed;
  allowed << "an integer multiple of agrid = " << agrid << " along " << axis;
  require(std::isfinite(box) && box > 0. && n >= 1 && std::abs(ratio - n) < 1e-9 * ratio, "LBFluid",
          "box_l", allowed.str().c_str(), box);
  return static_cast<int>(n);
}

int fold(int i, int n) {
  i %= n;
  return i < 0 ? i + n : i;
}

Populations equilibrium(double rho, Vector3d const &j) {
  // second-order equilibrium w_i [rho + 3 c.j + 9/2 (c.j)^2/rho - 3/2 j^2/rho]
  Populations f{};
  double const j2 = j.squaredNorm();
  for (int i = 0; i < Q; ++i) {
    double const cj = c[i][0] * j[0] + c[i][1] * j[1] + c[i][2] * j[2];
    f[i] = w[i] * (rho + 3. * cj + 4.5 * cj * cj / rho - 1.5 * j2 / rho);
  }
  return f;
}

} // namespace

LBFluid::LBFluid(LBParameters const &params, Vector3d const &box_l, Vector3i const &node_grid)
    : m_params(params) {
  m_shape = Vector3i(box_nodes(box_l[0], params.agrid, "x"), box_nodes(box_l[1], params.agrid, "y"),
                     box_nodes(box_l[2], params.agrid, "z"));
  // this rank's block of the grid of ranks (rank = x + gx (y + gy z)); the
  // nodes of an axis are shared as evenly as the division allows
  auto const &comm = communication::Communicator::world();
  m_rank_grid = communication::rank_grid(comm.size(), node_grid);
  Vector3i const &g = m_rank_grid;
  for (int a = 0; a < 3; ++a)
    if (g[a] > m_shape[a])
      throw std::invalid_argument("LBFluid: " + std::to_string(g[a]) + " ranks along axis " +
                                  std::to_string(a) + " need at least as many nodes (got " +
                                  std::to_string(m_shape[a]) + "); choose another node_grid");
  Vector3i const at(comm.rank() % g[0], comm.rank() / g[0] % g[1], comm.rank() / (g[0] * g[1]));
  auto const rank_of = [&](Vector3i const &r) { return r[0] + g[0] * (r[1] + g[1] * r[2]); };
  Vector3i first, count;
  for (int a = 0; a < 3; ++a) {
    first[a] = block_start(a, at[a]);
    count[a] = block_start(a, at[a] + 1) - first[a];
    for (int side = 0; side < 2; ++side) {
      Vector3i r = at;
      r[a] = (r[a] + (side ? 1 : g[a] - 1)) % g[a];
      m_neighbour[a][side] = rank_of(r);
    }
  }
  m_block = LatticeBlock(count, first);
  for (int a = 0; a < 3; ++a) { // which block each coordinate is in
    m_rank_coord[a].resize(static_cast<std::size_t>(m_shape[a]));
    m_in_block[a].resize(static_cast<std::size_t>(m_shape[a]));
    for (int r = 0, x = 0; r < g[a]; ++r)
      for (; x < block_start(a, r + 1); ++x) {
        m_rank_coord[a][x] = r;
        m_in_block[a][x] = r == at[a];
      }
  }
  for (int i = 0; i < Q; ++i)
    m_shift[i] = m_block.shift(c[i][0], c[i][1], c[i][2]);
  // each direction array starts on a cache line
  std::ptrdiff_t const stride = (m_block.size + 7) / 8 * 8;
  require(stride < std::numeric_limits<std::int32_t>::max(), "LBFluid", "box_l",
          "at most 2^31 lattice nodes per block (coupling stencils use 32-bit indices)", stride);
  require(m_shape.cast<double>().prod() < std::numeric_limits<std::int32_t>::max(), "LBFluid",
          "box_l", "at most 2^31 lattice nodes (coupling stencils use 32-bit indices)",
          m_shape.cast<double>().prod());
  m_block.size = stride;
  m_pop.assign(static_cast<std::size_t>(Q * stride), 0.);
  m_mask.assign(static_cast<std::size_t>(stride), 0.); // ghosts count as solid in the kernel
  m_boundary.assign(static_cast<std::size_t>(stride), -1);
  m_gamma_shear = params.gamma_shear();
  m_gamma_bulk = params.gamma_bulk();
  m_rho0_lu = params.density_lu();
  set_ext_force_density(params.ext_force_density);
  // Start at rest: the physical momentum j + F/2 is zero when j = -F/2. The
  // start is a reversed state (see m_reversed): n_i of every node in the slot
  // opp(i) of its upstream neighbour, i.e. everywhere in array opp(i).
  Populations const start = equilibrium(m_rho0_lu, -0.5 * m_ext_force_lu);
  for (int i = 0; i < Q; ++i)
    std::fill_n(m_pop.data() + opposite[i] * stride, stride, start[i] - w[i] * m_rho0_lu);
  m_reversed = true;
  rebuild_boundaries(); // marks the interior nodes as fluid
}

void LBFluid::set_ext_force_density(Vector3d const &f) {
  require(f.allFinite(), "LBFluid", "ext_force_density", "finite", f.transpose());
  m_params.ext_force_density = f;
  m_ext_force_lu = f * m_params.force_density_to_lu();
}

std::ptrdiff_t LBFluid::local_index(Vector3i const &node) const {
  // the periodic image in the lattice, then relative to the block; a block
  // that spans its axis folds there too (its ghosts are its own images)
  Vector3i local;
  for (int a = 0; a < 3; ++a) {
    local[a] = fold(node[a], m_shape[a]) - m_block.offset[a];
    if (m_rank_grid[a] == 1)
      local[a] = fold(local[a], m_block.n[a]);
    else if (local[a] > m_block.n[a]) // the ghost below the first node of the lattice
      local[a] -= m_shape[a];
    else if (local[a] < -1)
      local[a] += m_shape[a];
  }
  return m_block.interior_index(local);
}

bool LBFluid::owns(Vector3i const &node) const {
  for (int a = 0; a < 3; ++a) {
    int const local = fold(node[a], m_shape[a]) - m_block.offset[a];
    if (local < 0 || local >= m_block.n[a])
      return false;
  }
  return true;
}

int LBFluid::global_boundary(Vector3i const &node) const {
  Vector3i const &n = m_shape;
  std::size_t const at =
      fold(node[0], n[0]) +
      static_cast<std::size_t>(n[0]) *
          (fold(node[1], n[1]) + static_cast<std::size_t>(n[1]) * fold(node[2], n[2]));
  return m_global_boundary[at];
}

void LBFluid::require_one_rank(char const *what) const {
  int const ranks = communication::Communicator::world().size();
  if (ranks > 1)
    throw std::invalid_argument(std::string("LBFluid: ") + what +
                                " runs on one rank only for now (this run has " +
                                std::to_string(ranks) + "): LB checkpoints are not decomposed yet");
}

Vector3d LBFluid::node_position(Vector3i const &node) const {
  return (node.cast<double>().array() + 0.5).matrix() * m_params.agrid;
}

// ---------------------------------------------------------------------------
// The kernel
// ---------------------------------------------------------------------------

namespace {
/// Nodes per work item of the kernel (a contiguous run of one z plane).
constexpr std::ptrdiff_t chunk_nodes = 1024;
// Prefetched kernel: blocks of one cache line of doubles, prefetching this
// many nodes ahead (64 was the best of 64-512 at 128^3 on this machine).
constexpr std::ptrdiff_t block_nodes = 8, prefetch_nodes = 64;
// Populations above this size are prefetched. Measured on one thread here
// (forcing each kernel in turn, same process): the plain loop wins by 10-25%
// up to 48^3 (19 MB), the prefetched one from 56^3 (30 MB) on, by 35% there
// and 50-65% at 64^3-128^3 (1.3-1.5x on 2 threads); this core's share of the
// L3 cache is 32 MB. A coupled step also reads the force field and the
// coupling's stencils (and the particles, about as much again as their
// stencils), which evict populations between steps: they count too. With
// them, 2 ranks of the 100-RBC suspension (19 MB of populations, 3 MB of
// forces and 5 MB of stencils per rank) are 4-8% faster prefetched, and the
// fluid alone on those ranks 5-7% faster without (Zen 5, 2026-12-23).
constexpr std::size_t prefetch_bytes = 24u << 20;
} // namespace

template <bool ForceField, bool Prefetch> bool LBFluid::stream_collide() {
  // In place (AA pattern): from a reversed state each node pulls n_i from the
  // slot opp(i) of its upstream neighbour and pushes its post-collision f_i
  // to slot i of its downstream one; from a natural state it reads slot i and
  // writes slot opp(i) of its own. Either way a node reads and writes the
  // same 19 slots, which no other node touches.
  // The slot a node writes for direction i is the slot it read for opp(i):
  // in a reversed state array_i + shift_i (pushed downstream, where the
  // neighbour's opp(i) came from), in a natural state array_opp(i). So the
  // kernel needs 19 pointers, not 38 (fewer registers to spill).
  std::array<double *, Q> slots;
  std::ptrdiff_t const stride = m_block.size;
  for (int i = 0; i < Q; ++i) {
    double *const array_i = m_pop.data() + i * stride;
    double *const array_opp = m_pop.data() + opposite[i] * stride;
    slots[i] = m_reversed ? array_opp - m_shift[i] : array_i;
  }
  int const ny = m_block.n[1], nz = m_block.n[2];
  // The interior rows of one z plane, ghost x nodes included, are contiguous;
  // the ghost nodes are computed as solid (mask 0), and what they write is
  // overwritten by fill_ghosts()/fold_ghosts() and the boundary links.
  std::ptrdiff_t const plane_len = static_cast<std::ptrdiff_t>(ny) * m_block.padded[0];
  std::ptrdiff_t const chunks = (plane_len + chunk_nodes - 1) / chunk_nodes;
  // the coefficients of the collision, copied into locals of each work item
  // below: the compiler cannot keep a captured variable in a register, since
  // the stores through d0..d18 might alias it
  struct Coefficients {
    double gs, as, dg3, rho0, ex, ey, ez, vmax2;
  };
  Coefficients const coefficients{m_gamma_shear,
                                  1. + m_gamma_shear,
                                  (m_gamma_bulk - m_gamma_shear) / 3.,
                                  m_rho0_lu,
                                  m_ext_force_lu[0],
                                  m_ext_force_lu[1],
                                  m_ext_force_lu[2],
                                  m_params.max_lattice_velocity * m_params.max_lattice_velocity};
  double *__restrict force = m_force.data();
  double const *__restrict fluid = m_mask.data();
  constexpr double w0 = 1. / 3., w1 = 1. / 18., w2 = 1. / 36.;
  int unstable = 0;

  // the nodes [begin, begin + count) of a run (padded indices); returns 1 if
  // a node broke the limits. The 19 pointers are set up once per run: with a
  // call per prefetched block, GCC reloaded and spilled them for every block
  // (1.5x the instructions of 8 nodes of the plain loop).
  auto const span = [&](std::ptrdiff_t const begin, std::ptrdiff_t const count) -> int {
    auto const [gs, as, dg3, rho0, ex, ey, ez, vmax2] = coefficients;
    // the force field exists (and is read) only with ForceField
    double *__restrict fx = ForceField ? force + begin : nullptr;
    double *__restrict fy = ForceField ? force + stride + begin : nullptr;
    double *__restrict fz = ForceField ? force + 2 * stride + begin : nullptr;
    double const *__restrict fl = fluid + begin;
    double *p0 = slots[0] + begin;
    double *p1 = slots[1] + begin;
    double *p2 = slots[2] + begin;
    double *p3 = slots[3] + begin;
    double *p4 = slots[4] + begin;
    double *p5 = slots[5] + begin;
    double *p6 = slots[6] + begin;
    double *p7 = slots[7] + begin;
    double *p8 = slots[8] + begin;
    double *p9 = slots[9] + begin;
    double *p10 = slots[10] + begin;
    double *p11 = slots[11] + begin;
    double *p12 = slots[12] + begin;
    double *p13 = slots[13] + begin;
    double *p14 = slots[14] + begin;
    double *p15 = slots[15] + begin;
    double *p16 = slots[16] + begin;
    double *p17 = slots[17] + begin;
    double *p18 = slots[18] + begin;
    // the update of node x, with its flag of the stability watch
    auto const node = [&](std::ptrdiff_t const x, double &bad) __attribute__((always_inline)) {
      double const n0 = p0[x], n1 = p1[x], n2 = p2[x], n3 = p3[x], n4 = p4[x], n5 = p5[x],
                   n6 = p6[x], n7 = p7[x], n8 = p8[x], n9 = p9[x], n10 = p10[x], n11 = p11[x],
                   n12 = p12[x], n13 = p13[x], n14 = p14[x], n15 = p15[x], n16 = p16[x],
                   n17 = p17[x], n18 = p18[x];
      // moments of the deviations n_i - w_i rho_0, from the sums and
      // differences of opposite pairs (each used by several moments)
      double const s1 = n1 + n2, s3 = n3 + n4, s5 = n5 + n6, s7 = n7 + n8, s9 = n9 + n10,
                   s11 = n11 + n12, s13 = n13 + n14, s15 = n15 + n16, s17 = n17 + n18;
      double const m1 = n1 - n2, m3 = n3 - n4, m5 = n5 - n6, m7 = n7 - n8, m9 = n9 - n10,
                   m11 = n11 - n12, m13 = n13 - n14, m15 = n15 - n16, m17 = n17 - n18;
      double const pxx = s1 + s7 + s9 + s11 + s13;
      double const pyy = s3 + s7 + s9 + s15 + s17;
      double const pzz = s5 + s11 + s13 + s15 + s17;
      double const rho_dev = n0 + pxx + s3 + s5 + s15 + s17;
      double const jx = m1 + m7 + m9 + m11 + m13;
      double const jy = m3 + m7 - m9 + m15 + m17;
      double const jz = m5 + m11 - m13 + m15 - m17;
      double const pxy = s7 - s9, pxz = s11 - s13, pyz = s15 - s17;

      double Fx = ex, Fy = ey, Fz = ez;
      if constexpr (ForceField) {
        Fx += fx[x];
        Fy += fy[x];
        Fz += fz[x];
        fx[x] = 0.;
        fy[x] = 0.;
        fz[x] = 0.;
      }
      double const rho = rho0 + rho_dev;
      double const inv_rho = 1. / rho;
      double const jhx = jx + 0.5 * Fx, jhy = jy + 0.5 * Fy, jhz = jz + 0.5 * Fz;
      double const ux = jhx * inv_rho, uy = jhy * inv_rho, uz = jhz * inv_rho;
      // non-equilibrium stress Pi - Pi_eq (Pi_eq = rho/3 I + rho u u)
      double const rd3 = rho_dev * (1. / 3.);
      double const qxx = pxx - rd3 - jhx * ux, qyy = pyy - rd3 - jhy * uy,
                   qzz = pzz - rd3 - jhz * uz;
      double const qxy = pxy - jhx * uy, qxz = pxz - jhx * uz, qyz = pyz - jhy * uz;
      double const uf = ux * Fx + uy * Fy + uz * Fz;
      double const shift = dg3 * (qxx + qyy + qzz + uf);
      // post-collision stress minus rho/3 I, forcing included
      double const sxx = jhx * ux + gs * qxx + as * ux * Fx + shift;
      double const syy = jhy * uy + gs * qyy + as * uy * Fy + shift;
      double const szz = jhz * uz + gs * qzz + as * uz * Fz + shift;
      double const sxy = jhx * uy + gs * qxy + 0.5 * as * (ux * Fy + uy * Fx);
      double const sxz = jhx * uz + gs * qxz + 0.5 * as * (ux * Fz + uz * Fx);
      double const syz = jhy * uz + gs * qyz + 0.5 * as * (uy * Fz + uz * Fy);
      double const jpx = jx + Fx, jpy = jy + Fy, jpz = jz + Fz;
      double const a = rho_dev - 1.5 * (sxx + syy + szz);
      double const mask = fl[x]; // 1 on fluid nodes, 0 on solid and ghost ones

      double const e1 = w1 * (a + 4.5 * sxx), o1 = (3. * w1) * jpx;
      double const e3 = w1 * (a + 4.5 * syy), o3 = (3. * w1) * jpy;
      double const e5 = w1 * (a + 4.5 * szz), o5 = (3. * w1) * jpz;
      // diagonal pairs: w2 (a + 4.5 (s_aa + s_bb) +- 9 s_ab)
      double const txy = a + 4.5 * (sxx + syy), txz = a + 4.5 * (sxx + szz),
                   tyz = a + 4.5 * (syy + szz);
      double const e7 = w2 * (txy + 9. * sxy), o7 = (3. * w2) * (jpx + jpy);
      double const e9 = w2 * (txy - 9. * sxy), o9 = (3. * w2) * (jpx - jpy);
      double const e11 = w2 * (txz + 9. * sxz), o11 = (3. * w2) * (jpx + jpz);
      double const e13 = w2 * (txz - 9. * sxz), o13 = (3. * w2) * (jpx - jpz);
      double const e15 = w2 * (tyz + 9. * syz), o15 = (3. * w2) * (jpy + jpz);
      double const e17 = w2 * (tyz - 9. * syz), o17 = (3. * w2) * (jpy - jpz);
      // solid (and ghost) nodes are kept at rest (mask 0); the slots that
      // matter are rewritten by the halo exchange and the boundary links
      p0[x] = mask * (w0 * a);
      p2[x] = mask * (e1 + o1);
      p1[x] = mask * (e1 - o1);
      p4[x] = mask * (e3 + o3);
      p3[x] = mask * (e3 - o3);
      p6[x] = mask * (e5 + o5);
      p5[x] = mask * (e5 - o5);
      p8[x] = mask * (e7 + o7);
      p7[x] = mask * (e7 - o7);
      p10[x] = mask * (e9 + o9);
      p9[x] = mask * (e9 - o9);
      p12[x] = mask * (e11 + o11);
      p11[x] = mask * (e11 - o11);
      p14[x] = mask * (e13 + o13);
      p13[x] = mask * (e13 - o13);
      p16[x] = mask * (e15 + o15);
      p15[x] = mask * (e15 - o15);
      p18[x] = mask * (e17 + o17);
      p17[x] = mask * (e17 - o17);
      // 1 on a fluid node outside the limits of check_stability(): a speed
      // above the limit or a density that is not positive and finite (NaN
      // fails every comparison)
      double const u2 = ux * ux + uy * uy + uz * uz;
      bad = u2 <= vmax2 && rho > 0. && rho < infinity ? 0. : mask;
    };
    // stability watch, as a sum that vectorises: the number of flagged nodes
    double bad_sum = 0.;
    std::ptrdiff_t x0 = 0;
    if constexpr (Prefetch) {
      // Blocks of one cache line per stream, each prefetching the lines
      // prefetch_nodes ahead: the hardware prefetcher alone does not keep up
      // with 19 read-modify-write streams (plus mask and force), and the
      // kernel's memory time and arithmetic would not overlap.
      // (inlined: GCC takes a call of it for one without effects, and drops it)
      auto const prefetch =
          [](std::ptrdiff_t const at, auto *const... p) __attribute__((always_inline)) {
        (__builtin_prefetch(p + at, 1, 3), ...);
      };
      // the watch per lane, reduced once after the blocks
      double lane_bad[block_nodes] = {};
      for (; x0 + block_nodes <= count; x0 += block_nodes) {
        std::ptrdiff_t const ahead = x0 + prefetch_nodes;
        prefetch(ahead, p0, p1, p2, p3, p4, p5, p6, p7, p8, p9, p10, p11, p12, p13, p14, p15, p16,
                 p17, p18);
        __builtin_prefetch(fl + ahead, 0, 3);
        if constexpr (ForceField)
          prefetch(ahead, fx, fy, fz);
#pragma omp simd
        for (std::ptrdiff_t l = 0; l < block_nodes; ++l) {
          double bad;
          node(x0 + l, bad);
          lane_bad[l] += bad;
        }
      }
      for (std::ptrdiff_t l = 0; l < block_nodes; ++l)
        bad_sum += lane_bad[l];
    }
#pragma omp simd reduction(+ : bad_sum)
    for (std::ptrdiff_t x = x0; x < count; ++x) {
      double bad;
      node(x, bad);
      bad_sum += bad;
    }
    return static_cast<int>(bad_sum > 0.);
  };

  // one work item: a contiguous run of one z plane
  auto const update = [&](std::ptrdiff_t item) {
    int const z = 1 + static_cast<int>(item / chunks);
    std::ptrdiff_t const chunk = item % chunks;
    return span(m_block.index(0, 1, z) + chunk * chunk_nodes,
                std::min(chunk_nodes, plane_len - chunk * chunk_nodes));
  };
  std::ptrdiff_t const items = nz * chunks;
  if (omp_get_max_threads() > 1) {
#pragma omp parallel for schedule(static) reduction(| : unstable)
    for (std::ptrdiff_t item = 0; item < items; ++item)
      unstable |= update(item);
  } else { // no OpenMP region: a one-thread region costs a microsecond
    for (std::ptrdiff_t item = 0; item < items; ++item)
      unstable |= update(item);
  }
  return unstable != 0;
}

void LBFluid::step() {
  std::size_t const stencil_bytes = m_stencils.valid ? m_stencils.index.size() * 16 : 0;
  std::size_t const bytes =
      (m_pop.size() + (m_force_active ? m_force.size() : 0)) * sizeof(double) +
      stencil_bytes; // index, weight, slot: 16 bytes an entry
  bool const prefetch = m_prefetch.value_or(bytes > prefetch_bytes);
  bool const unstable =
      m_force_active ? (prefetch ? stream_collide<true, true>() : stream_collide<true, false>())
                     : (prefetch ? stream_collide<false, true>() : stream_collide<false, false>());
  m_reversed = !m_reversed;
  m_force_active = false;
  refresh_derived_slots(true);
  ++m_steps;
  // the state is complete: the error describes the state after the step
  if (communication::Communicator::world().any(unstable))
    check_stability();
}

void LBFluid::run(long long n) {
  require(n >= 0, "LBFluid.run", "steps", ">= 0", n);
  for (long long i = 0; i < n; ++i)
    step();
}

void LBFluid::check_stability() const {
  // Called on every rank when a kernel flagged a node: the first such node of
  // the lattice (z, y, x order) names the error, raised on every rank.
  auto const &comm = communication::Communicator::world();
  Vector3i const &n = m_block.n;
  std::string message;
  // none found: the largest index the two ints below can hold
  long long first_index =
      static_cast<long long>(std::numeric_limits<int>::max()) << 31 | 0x7fffffff;
  for (int z = 0; z < n[2] && message.empty(); ++z)
    for (int y = 0; y < n[1] && message.empty(); ++y)
      for (int x = 0; x < n[0] && message.empty(); ++x) {
        Vector3i const node = Vector3i(x, y, z) + m_block.offset;
        std::ptrdiff_t const idx = local_index(node);
        if (!is_fluid(idx))
          continue;
        auto const [rho, j] = moments(idx); // the state after the step
        double const u = j.norm() / rho;
        if (!(u <= m_params.max_lattice_velocity && rho > 0. && rho < infinity)) {
          std::ostringstream msg;
          msg << "LBFluid: the fluid became unstable at LB step " << m_steps << ", node ("
              << node[0] << ", " << node[1] << ", " << node[2] << "): density " << rho
              << " (lattice units), speed " << u
              << " lattice units (limit max_lattice_velocity = " << m_params.max_lattice_velocity
              << "). Reduce the forcing or the wall velocity, or refine tau.";
          if (comm.size() > 1)
            msg << " [found by rank " << comm.rank() << " of " << comm.size() << "]";
          message = msg.str();
          first_index = node[0] + static_cast<long long>(m_shape[0]) *
                                      (node[1] + static_cast<long long>(m_shape[1]) * node[2]);
        }
      }
  // the rank with the earliest node (its lattice index reduced as two ints)
  int const high = static_cast<int>(first_index >> 31);
  int const low = static_cast<int>(first_index & 0x7fffffff);
  int const best_high = comm.min(high);
  int const best_low = comm.min(high == best_high ? low : std::numeric_limits<int>::max());
  bool const earliest = !message.empty() && high == best_high && low == best_low;
  int const owner = comm.min(earliest ? comm.rank() : comm.size());
  if (owner == comm.size()) // flagged in the collision, gone after the streaming
    throw SimulationError(
        "LBFluid: the fluid became unstable at LB step " + std::to_string(m_steps) +
        ": a fluid node collided with a density that is not positive and finite, or a speed "
        "that is NaN or above max_lattice_velocity, though no node of the state after the step "
        "shows it. Reduce the forcing or the wall velocity, or refine tau.");
  throw SimulationError(comm.broadcast(message, owner));
}

// ---------------------------------------------------------------------------
// Ghost layer and boundaries
// ---------------------------------------------------------------------------

void LBFluid::transfer_layer(int axis, int side, int sign, int from, int to) {
  // The layer is cut into rows contiguous in memory: single nodes (x layers,
  // interior y and z), padded x rows (y layers, interior z) or whole padded
  // planes (z layers), so that a later axis carries the edges and corners an
  // earlier one filled. To oneself the rows are copied; to another rank they
  // are packed into one message.
  LatticeBlock const &b = m_block;
  Vector3i const &n = b.n;
  int const px = b.padded[0], py = b.padded[1];
  auto const for_rows = [&](int layer, auto &&fn) {
    for (int k = 1; k < Q; ++k) {
      if (c[k][axis] != sign)
        continue;
      double *pk = m_pop.data() + k * b.size;
      if (axis == 0) {
        for (int z = 1; z <= n[2]; ++z)
          for (int y = 1; y <= n[1]; ++y)
            fn(pk + b.index(layer, y, z), std::ptrdiff_t{1});
      } else if (axis == 1) {
        for (int z = 1; z <= n[2]; ++z)
          fn(pk + b.index(0, layer, z), std::ptrdiff_t{px});
      } else {
        fn(pk + b.index(0, 0, layer), static_cast<std::ptrdiff_t>(px) * py);
      }
    }
  };
  int const dest = m_neighbour[axis][side > 0 ? 1 : 0];
  int const source = m_neighbour[axis][side > 0 ? 0 : 1];
  auto const &comm = communication::Communicator::world();
  if (dest == comm.rank()) { // the block spans the axis: its own periodic image
    std::ptrdiff_t const layer_stride = axis == 0 ? 1 : axis == 1 ? b.stride_y : b.stride_z;
    std::ptrdiff_t const delta = (to - from) * layer_stride;
    if (axis == 0) {
      // Single nodes a lattice row apart, each copy missing the cache twice:
      // a plain loop that prefetches 16 rows ahead (the x layers took 15% of
      // the kernel's time at 128^3 through for_rows, 5% this way).
      // Array by array (the prefetch runs on into the next plane), the planes
      // shared among the threads on large lattices.
      std::ptrdiff_t const ahead = 16 * b.stride_y;
      auto const plane = [&](double *const pk, int z) {
        for (int y = 1; y <= n[1]; ++y) {
          double *const node = pk + b.index(from, y, z);
          __builtin_prefetch(node + ahead, 0, 3);
          __builtin_prefetch(node + ahead + delta, 1, 3);
          node[delta] = node[0];
        }
      };
      bool const threads = run_parallel(static_cast<long long>(n[1]) * n[2]);
      for (int k = 1; k < Q; ++k) {
        if (c[k][0] != sign)
          continue;
        double *const pk = m_pop.data() + k * b.size;
        if (threads) {
#pragma omp parallel for schedule(static)
          for (int z = 1; z <= n[2]; ++z)
            plane(pk, z);
        } else {
          for (int z = 1; z <= n[2]; ++z)
            plane(pk, z);
        }
      }
      return;
    }
    for_rows(from, [&](double *row, std::ptrdiff_t len) { std::copy_n(row, len, row + delta); });
    return;
  }
  m_halo_send.clear();
  for_rows(from, [&](double *row, std::ptrdiff_t len) {
    m_halo_send.insert(m_halo_send.end(), row, row + len);
  });
  m_halo_recv.resize(m_halo_send.size());
  comm.exchange(m_halo_send.data(), dest, m_halo_recv.data(), source, m_halo_send.size());
  double const *in = m_halo_recv.data();
  for_rows(to, [&](double *row, std::ptrdiff_t len) {
    std::copy_n(in, len, row);
    in += len;
  });
}

void LBFluid::fill_ghosts() {
  // A reversed state: a node near the block edge finds n_i in slot opp(i) of
  // its upstream neighbour, which may be a ghost: the ghost layer gets the
  // neighbouring block's edge layer (the periodic image on one rank), axis by
  // axis. Array k is read from ghosts on the +c_k side only.
  Vector3i const &n = m_block.n;
  for (int axis = 0; axis < 3; ++axis) {
    transfer_layer(axis, -1, +1, 1, n[axis] + 1); // first layer to the -axis neighbour's ghosts
    transfer_layer(axis, +1, -1, n[axis], 0);     // last layer to the +axis neighbour's
  }
}

void LBFluid::fold_ghosts() {
  // After a step from a reversed state, f_i of a node at the block edge went
  // to slot i of a ghost node on the +c_i side: it belongs to the neighbouring
  // block's edge layer (the periodic image on one rank). In the reverse order
  // of fill_ghosts() (z, y, x), so that values in edge and corner ghosts reach
  // the interior in two or three moves.
  Vector3i const &n = m_block.n;
  for (int axis = 2; axis >= 0; --axis) {
    transfer_layer(axis, +1, +1, n[axis] + 1, 1);
    transfer_layer(axis, -1, -1, 0, n[axis]);
  }
}

void LBFluid::refresh_derived_slots(bool after_step) {
  if (m_reversed)
    fill_ghosts();
  else if (after_step)
    fold_ghosts(); // a natural state reads no ghosts; the fold only follows a step
  apply_boundary_links();
}

void LBFluid::apply_boundary_links() {
  if (m_boundaries.empty()) // (a rank may have no links of a boundary that others have)
    return;
  double *p = m_pop.data();
  // the momentum handed to each wall, summed per direction first: consecutive
  // links then add to different sums instead of waiting for one another
  auto &sums = m_link_sums;
  sums.assign(m_boundaries.size() * Q, 0.); // no allocation after the first step
  double const rest = 2. * m_rho0_lu;
  for (auto const &link : m_links) {
    // The fluid node pulls n_i across the wall: it gets back its own outgoing
    // f_ib (ib = opp(i)) plus the moving-wall term. Both live in slot i of the
    // node and slot ib of the solid (or ghost) source: in a reversed state f_ib
    // sits in the node's slot and n_i is read from the source's; after a step
    // from a reversed state f_ib was pushed to the source's slot and n_i is
    // read from the node's.
    std::ptrdiff_t const from = m_reversed ? link.node_slot : link.source_slot;
    std::ptrdiff_t const to = m_reversed ? link.source_slot : link.node_slot;
    double const outgoing = p[from];
    double const reflected = outgoing + link.wall_term;
    p[to] = reflected;
    // momentum handed to the wall: c_ib (n_ib + n_i) with full populations
    sums[link.boundary * Q + link.dir] += outgoing + reflected + rest * w[link.dir];
  }
  communication::Communicator::world().sum(sums.data(), sums.size());
  double const to_force = m_params.agrid / (m_params.tau * m_params.tau);
  for (std::size_t b = 0; b < m_boundaries.size(); ++b) {
    Vector3d momentum = Vector3d::Zero();
    for (int i = 1; i < Q; ++i)
      momentum -= sums[b * Q + i] * Vector3d(c[i][0], c[i][1], c[i][2]);
    m_boundaries[b].force = momentum * to_force;
  }
}

int LBFluid::add_boundary(std::shared_ptr<shapes::Shape const> shape, Vector3d const &velocity) {
  if (!shape)
    throw std::invalid_argument("LBBoundary: 'shape' must be a shape (got None)");
  require(velocity.allFinite(), "LBBoundary", "velocity", "finite", velocity.transpose());
  double const v_lu = velocity.norm() * m_params.velocity_to_lu();
  std::ostringstream allowed;
  allowed << "at most 0.2 agrid/tau = " << max_wall_velocity_lu / m_params.velocity_to_lu()
          << " in magnitude";
  require(v_lu <= max_wall_velocity_lu, "LBBoundary", "velocity", allowed.str().c_str(),
          velocity.transpose());
  require(m_boundaries.size() < 32000, "LBFluid", "boundaries", "fewer than 32000",
          m_boundaries.size());
  m_boundaries.push_back({std::move(shape), velocity, Vector3d::Zero()});
  rebuild_boundaries();
  return static_cast<int>(m_boundaries.size()) - 1;
}

void LBFluid::clear_boundaries() {
  m_boundaries.clear();
  rebuild_boundaries();
}

void LBFluid::rebuild_boundaries() {
  // their weights and slots depend on which nodes are fluid
  m_stencils.valid = m_stencils.valid_nodes = false;
  Vector3i const &n = m_block.n;
  // the geometry of the whole lattice, on every rank: links and coupling
  // stencils at a block edge need the nodes beyond it
  Vector3i const &shape = m_shape;
  m_global_boundary.assign(static_cast<std::size_t>(shape.prod()), -1);
  m_global_fluid.assign((m_global_boundary.size() + 63) / 64, ~std::uint64_t{0});
  if (!m_boundaries.empty())
    for (int z = 0; z < shape[2]; ++z)
      for (int y = 0; y < shape[1]; ++y)
        for (int x = 0; x < shape[0]; ++x) {
          Vector3d const pos = node_position({x, y, z});
          for (std::size_t b = 0; b < m_boundaries.size(); ++b)
            if (m_boundaries[b].shape->is_inside(pos)) {
              std::size_t const at = x + static_cast<std::size_t>(shape[0]) *
                                             (y + static_cast<std::size_t>(shape[1]) * z);
              m_global_boundary[at] = static_cast<std::int16_t>(b);
              m_global_fluid[at / 64] &= ~(std::uint64_t{1} << at % 64);
              break;
            }
        }
  m_fluid_stencil = m_global_fluid;
  if (!m_boundaries.empty())
    for (int z = 0; z < shape[2]; ++z)
      for (int y = 0; y < shape[1]; ++y)
        for (int x = 0; x < shape[0]; ++x) {
          bool fluid = true;
          for (int k = 0; k < 8; ++k) // (periodic: global_boundary() folds)
            fluid = fluid && global_boundary({x + (k & 1), y + (k >> 1 & 1), z + (k >> 2)}) < 0;
          std::size_t const at =
              x + static_cast<std::size_t>(shape[0]) * (y + static_cast<std::size_t>(shape[1]) * z);
          if (!fluid)
            m_fluid_stencil[at / 64] &= ~(std::uint64_t{1} << at % 64);
        }
  std::fill(m_mask.begin(), m_mask.end(), 0.);
  std::fill(m_boundary.begin(), m_boundary.end(), -1);
  for (int z = 0; z < n[2]; ++z)
    for (int y = 0; y < n[1]; ++y)
      for (int x = 0; x < n[0]; ++x) {
        std::ptrdiff_t const idx = m_block.interior_index({x, y, z});
        int const b = global_boundary(Vector3i(x, y, z) + m_block.offset);
        m_mask[idx] = b < 0 ? 1. : 0.;
        m_boundary[idx] = static_cast<std::int16_t>(b);
      }
  // A solid node is at rest: in a reversed state its slots hold what it sends,
  // zero deviation. (In a natural state its slots hold what it receives; the
  // next step sends the kernel's zeros, and the slots it received from its
  // fluid neighbours are the outgoing values their new bounce-back links need.)
  if (m_reversed)
    for (std::ptrdiff_t idx = 0; idx < m_block.size; ++idx)
      if (m_boundary[idx] >= 0)
        for (int i = 0; i < Q; ++i)
          m_pop[i * m_block.size + idx] = 0.;
  m_links.clear();
  double const to_lu = m_params.velocity_to_lu();
  for (int z = 0; z < n[2]; ++z)
    for (int y = 0; y < n[1]; ++y)
      for (int x = 0; x < n[0]; ++x) {
        Vector3i const node = Vector3i(x, y, z) + m_block.offset;
        std::ptrdiff_t const idx = m_block.interior_index({x, y, z});
        if (!is_fluid(idx))
          continue;
        for (int i = 1; i < Q; ++i) {
          int const b = global_boundary(node - Vector3i(c[i][0], c[i][1], c[i][2]));
          if (b < 0)
            continue;
          Vector3d const uw = m_boundaries[b].velocity * to_lu;
          double const cu = c[i][0] * uw[0] + c[i][1] * uw[1] + c[i][2] * uw[2];
          m_links.push_back({i * m_block.size + idx, opposite[i] * m_block.size + idx - m_shift[i],
                             i, b, 6. * w[i] * m_rho0_lu * cu});
        }
      }
  refresh_derived_slots(false);
}

// ---------------------------------------------------------------------------
// Node access
// ---------------------------------------------------------------------------

std::ptrdiff_t LBFluid::slot(int i, std::ptrdiff_t idx) const {
  return m_reversed ? opposite[i] * m_block.size + idx - m_shift[i] : i * m_block.size + idx;
}

Populations LBFluid::gather(std::ptrdiff_t idx) const {
  Populations n{};
  for (int i = 0; i < Q; ++i)
    n[i] = m_pop[slot(i, idx)];
  return n;
}

Vector3d LBFluid::node_force_lu(std::ptrdiff_t idx) const {
  Vector3d f = m_ext_force_lu;
  if (m_force_active)
    for (int k = 0; k < 3; ++k)
      f[k] += m_force[k * m_block.size + idx];
  return f;
}

double LBFluid::node_density(Vector3i const &node) const {
  std::ptrdiff_t const idx = owned_index(node);
  if (!is_fluid(idx))
    return m_params.density;
  double const a = m_params.agrid;
  return moments(idx).first / (a * a * a);
}

Vector3d LBFluid::node_velocity(Vector3i const &node) const {
  std::ptrdiff_t const idx = owned_index(node);
  if (!is_fluid(idx))
    return m_boundaries[m_boundary[idx]].velocity;
  auto const [rho, j] = moments(idx);
  return (j + 0.5 * node_force_lu(idx)) / rho / m_params.velocity_to_lu();
}

namespace {
/// The one density and momentum sum outside the kernel (node access, totals,
/// coupling) of populations @p n (deviations from w_i rho0): rho, j_x, j_y,
/// j_z of one node (T = double) or of the nodes in the lanes of vectors (T =
/// Lanes8). The sums skip the zero components of c_i but keep the order of i
/// (the rounding of sum n_i c_i).
template <typename T>
__attribute__((always_inline)) inline std::array<T, 4> node_moments(T const *n, double rho0) {
  T rho = rho0 + n[0];
  for (int i = 1; i < Q; ++i)
    rho += n[i];
  return {rho, n[1] - n[2] + n[7] - n[8] + n[9] - n[10] + n[11] - n[12] + n[13] - n[14],
          n[3] - n[4] + n[7] - n[8] - n[9] + n[10] + n[15] - n[16] + n[17] - n[18],
          n[5] - n[6] + n[11] - n[12] - n[13] + n[14] + n[15] - n[16] - n[17] + n[18]};
}
inline std::pair<double, Vector3d> sum_moments(double const *n, double rho0) {
  auto const [rho, jx, jy, jz] = node_moments(n, rho0);
  return {rho, Vector3d(jx, jy, jz)};
}
} // namespace

std::pair<double, Vector3d> LBFluid::moments(std::ptrdiff_t idx) const {
  // the populations this node collides in the next step
  Populations const n = gather(idx);
  return sum_moments(n.data(), m_rho0_lu);
}

Populations LBFluid::node_populations(Vector3i const &node) const {
  Populations n = gather(owned_index(node));
  double const a3 = std::pow(m_params.agrid, 3);
  for (int i = 0; i < Q; ++i)
    n[i] = (n[i] + w[i] * m_rho0_lu) / a3;
  return n;
}

void LBFluid::set_node_populations(Vector3i const &node, Populations const &pop_in) {
  double const a3 = std::pow(m_params.agrid, 3);
  double rho = 0.;
  for (int i = 0; i < Q; ++i) {
    require(std::isfinite(pop_in[i]), "LBFluid", "population", "finite", pop_in[i]);
    rho += pop_in[i];
  }
  require(rho > 0., "LBFluid", "population", "a set with positive sum (density)", rho);
  require(global_boundary(node) < 0, "LBFluid", "node", "a fluid node (not a boundary node)",
          node.transpose());
  for (int i = 0; i < Q; ++i) {
    Vector3i const from = node - Vector3i(c[i][0], c[i][1], c[i][2]);
    if (global_boundary(from) >= 0)
      continue; // a bounce-back link: set by the boundary, not free
    // reversed state: n_i lives in slot opp(i) of the upstream neighbour
    // (written at its interior image, by its rank; fill_ghosts() copies it
    // to the ghosts)
    Vector3i const &holder = m_reversed ? from : node;
    if (!owns(holder))
      continue;
    std::ptrdiff_t const at = m_reversed ? opposite[i] * m_block.size + local_index(from)
                                         : i * m_block.size + local_index(node);
    m_pop[at] = pop_in[i] * a3 - w[i] * m_rho0_lu;
  }
  refresh_derived_slots(false);
}

void LBFluid::set_node_density_velocity(Vector3i const &node, double rho, Vector3d const &u) {
  require(std::isfinite(rho) && rho > 0., "LBFluid", "density", "> 0", rho);
  require(u.allFinite(), "LBFluid", "velocity", "finite", u.transpose());
  double const u_lu = u.norm() * m_params.velocity_to_lu();
  std::ostringstream allowed;
  allowed << "below max_lattice_velocity*agrid/tau = "
          << m_params.max_lattice_velocity / m_params.velocity_to_lu();
  require(u_lu < m_params.max_lattice_velocity, "LBFluid", "velocity", allowed.str().c_str(),
          u.norm());
  double const a3 = std::pow(m_params.agrid, 3);
  double const rho_lu = rho * a3;
  // equilibrium for the half-step velocity: j = rho u - F/2. The pending
  // force field is the owner's: every rank needs it, since the ranks holding
  // the upstream neighbours write the node's populations in a reversed state
  // (the others add zeros: exact)
  Vector3d field = Vector3d::Zero();
  if (m_force_active && owns(node)) {
    std::ptrdiff_t const idx = local_index(node);
    for (int k = 0; k < 3; ++k)
      field[k] = m_force[k * m_block.size + idx];
  }
  communication::Communicator::world().sum(field.data(), 3);
  Vector3d const j = rho_lu * u * m_params.velocity_to_lu() - 0.5 * (m_ext_force_lu + field);
  Populations f = equilibrium(rho_lu, j);
  for (auto &v : f)
    v /= a3;
  set_node_populations(node, f);
}

bool LBFluid::node_is_boundary(Vector3i const &node) const {
  return global_boundary(node) >= 0;
}

int LBFluid::node_boundary(Vector3i const &node) const {
  return global_boundary(node);
}

std::ptrdiff_t LBFluid::owned_index(Vector3i const &node) const {
  if (!owns(node))
    throw std::invalid_argument("LBFluid: node (" + std::to_string(node[0]) + ", " +
                                std::to_string(node[1]) + ", " + std::to_string(node[2]) +
                                ") is not on this rank");
  return local_index(node);
}

void LBFluid::allocate_force_field() {
  if (m_force.empty())
    m_force.assign(3 * static_cast<std::size_t>(m_block.size), 0.);
}

void LBFluid::add_node_force_density(Vector3i const &node, Vector3d const &f) {
  if (!owns(node))
    return;
  std::ptrdiff_t const idx = local_index(node);
  Vector3d const f_lu = f * m_params.force_density_to_lu();
  allocate_force_field();
  for (int k = 0; k < 3; ++k)
    m_force[k * m_block.size + idx] += f_lu[k];
  m_force_active = true;
}

void LBFluid::build_stencils(std::vector<Vector3d> const &pos) {
  Stencils &st = m_stencils;
  st.valid = false;
  int const n = static_cast<int>(pos.size());
  int const lost = first_not_within(pos, DBL_MAX); // not finite
  if (lost < n)
    throw SimulationError("LB coupling: the position of coupled particle " + std::to_string(lost) +
                          " is not finite");
  std::size_t const entries = 8 * static_cast<std::size_t>(n);
  m_new_index.resize(entries);
  st.weight.resize(entries);
  m_stencil_total.resize(pos.size());
  // on one rank, every particle is this rank's (set here, not in the loop)
  bool const split = m_rank_grid.prod() > 1;
  st.owner.assign(pos.size(), 0);
  st.touches.assign(pos.size(), 1);
  // The 8 nodes around each position (node i has its centre at (i + 1/2) agrid)
  // and their trilinear weights, renormalised over the fluid nodes: for one
  // particle as 8-lane vectors, one lane per node (one(); GCC 12 does not
  // vectorise the loop over the particles, and the body is inlined by force,
  // which it no longer is at this size otherwise), and for eight particles at
  // once with one lane per particle where that is possible (eight()). A
  // stencil whose 8 nodes are all fluid, as nearly all are, needs one bit
  // (m_fluid_stencil) instead of 8 lookups. The total adds the weights in
  // node order, as a loop over the nodes did.
  // Indices are those of the whole lattice (x fastest). With several ranks,
  // only the particles whose stencils touch this rank's block get theirs
  // (the others' entries are -1: no node, weight 0); every rank finds every
  // particle's owner.
  double const inv_agrid = 1. / m_params.agrid;
  int const nx = m_shape[0], ny = m_shape[1], nz = m_shape[2];
  auto const sy = static_cast<std::int32_t>(nx);
  auto const sz = static_cast<std::int32_t>(nx) * ny;
  std::uint64_t const *fluid_bits = m_global_fluid.data();
  std::uint64_t const *stencil_bits = m_fluid_stencil.data();
  std::int32_t *index = m_new_index.data();
  double *weight = st.weight.data();
  double *total_out = m_stencil_total.data();
  int *owner = st.owner.data();
  char *touches = st.touches.data();
  char const *in_x = m_in_block[0].data(), *in_y = m_in_block[1].data(),
             *in_z = m_in_block[2].data();
  int const *rank_x = m_rank_coord[0].data(), *rank_y = m_rank_coord[1].data(),
            *rank_z = m_rank_coord[2].data();
  int const grid_x = m_rank_grid[0], grid_y = m_rank_grid[1];
  double const *xs = n > 0 ? pos.data()->data() : nullptr; // three contiguous doubles each
  auto const no_nodes = [=](int p) { // a particle whose stencil misses this rank's block
    Index8 const none = {-1, -1, -1, -1, -1, -1, -1, -1};
    Lanes8 const zero = {};
    std::memcpy(index + 8 * p, &none, sizeof none);
    std::memcpy(weight + 8 * p, &zero, sizeof zero);
    total_out[p] = 1.; // its ranks check it
  };
  auto const one = [=](int p) __attribute__((always_inline)) {
    double const s0 = xs[3 * p] * inv_agrid - 0.5, s1 = xs[3 * p + 1] * inv_agrid - 0.5,
                 s2 = xs[3 * p + 2] * inv_agrid - 0.5;
    double const f0 = std::floor(s0), f1 = std::floor(s1), f2 = std::floor(s2);
    // periodic image of the lower node
    int const b0 = periodic_image(f0, nx), b1 = periodic_image(f1, ny), b2 = periodic_image(f2, nz);
    int const c0 = b0 + 1 == nx ? 0 : b0 + 1, c1 = b1 + 1 == ny ? 0 : b1 + 1,
              c2 = b2 + 1 == nz ? 0 : b2 + 1; // the upper node
    std::int32_t const x[2] = {b0, c0};
    std::int32_t const y[2] = {sy * b1, sy * c1};
    std::int32_t const z[2] = {sz * b2, sz * c2};
    if (split) {
      owner[p] = rank_x[b0] + grid_x * (rank_y[b1] + grid_y * rank_z[b2]);
      touches[p] = (in_x[b0] | in_x[c0]) & (in_y[b1] | in_y[c1]) & (in_z[b2] | in_z[c2]);
      if (!touches[p]) {
        no_nodes(p);
        return;
      }
    }
    // the 8 nodes as the lanes of one vector, node k = dx + 2 dy + 4 dz
    double const ux = s0 - f0, uy = s1 - f1, uz = s2 - f2;
    double const vx = 1. - ux, vy = 1. - uy, vz = 1. - uz;
    Lanes8 const wx = {vx, ux, vx, ux, vx, ux, vx, ux}, wy = {vy, vy, uy, uy, vy, vy, uy, uy},
                 wz = {vz, vz, vz, vz, uz, uz, uz, uz};
    Index8 const idx = Index8{x[0], x[1], x[0], x[1], x[0], x[1], x[0], x[1]} +
                       Index8{y[0], y[0], y[1], y[1], y[0], y[0], y[1], y[1]} +
                       Index8{z[0], z[0], z[0], z[0], z[1], z[1], z[1], z[1]};
    Lanes8 w = wx * wy * wz;
    if (!is_fluid_bit(stencil_bits, x[0] + y[0] + z[0])) { // 0 on a boundary node
      Mask8 fluid;
      for (int k = 0; k < 8; ++k)
        fluid[k] = is_fluid_bit(fluid_bits, idx[k]) ? -1 : 0;
      Lanes8 const zero = {};
      w = fluid ? w : zero;
    }
    double const total = ((((((w[0] + w[1]) + w[2]) + w[3]) + w[4]) + w[5]) + w[6]) + w[7];
    double const inv_total = total > 1e-12 ? 1. / total : 0.;
    std::memcpy(index + 8 * p, &idx, sizeof idx);
    Lanes8 const normalised = w * inv_total;
    std::memcpy(weight + 8 * p, &normalised, sizeof normalised);
    total_out[p] = total;
  };
  // Eight particles at a time, one per lane (the same operations as one()):
  // when all eight lie in the box, touch this rank's block and have all-fluid
  // stencils, as nearly all do; one() takes the others.
  auto const eight = [=](int g) __attribute__((always_inline)) {
    int const p0 = 8 * g;
    Lanes8 s[3], f[3];
    for (int d = 0; d < 3; ++d)
      for (int l = 0; l < 8; ++l) {
        s[d][l] = xs[3 * (p0 + l) + d] * inv_agrid - 0.5;
        f[d][l] = std::floor(s[d][l]);
      }
    int const n_of[3] = {nx, ny, nz};
    bool inside = true;
    for (int d = 0; d < 3; ++d)
      for (int l = 0; l < 8; ++l)
        inside = inside && f[d][l] >= 0. && f[d][l] < n_of[d];
    if (!inside) {
      for (int l = 0; l < 8; ++l)
        one(p0 + l);
      return;
    }
    Index8 b[3], c[3];
    for (int d = 0; d < 3; ++d) {
      b[d] = __builtin_convertvector(f[d], Index8);
      c[d] = b[d] + 1 == n_of[d] ? 0 : b[d] + 1;
    }
    Index8 const y0 = sy * b[1], y1 = sy * c[1], z0 = sz * b[2], z1 = sz * c[2];
    Index8 const lowest = b[0] + y0 + z0;
    bool fluid = true;
    for (int l = 0; l < 8; ++l)
      fluid = fluid && is_fluid_bit(stencil_bits, lowest[l]);
    int touching = 8;
    if (split) { // as one(): the owner, and no nodes where the stencil misses the block
      touching = 0;
      for (int l = 0; l < 8; ++l) {
        int const p = p0 + l;
        owner[p] = rank_x[b[0][l]] + grid_x * (rank_y[b[1][l]] + grid_y * rank_z[b[2][l]]);
        touches[p] = (in_x[b[0][l]] | in_x[c[0][l]]) & (in_y[b[1][l]] | in_y[c[1][l]]) &
                     (in_z[b[2][l]] | in_z[c[2][l]]);
        touching += touches[p];
        if (!touches[p])
          no_nodes(p);
      }
    }
    if (touching == 0)
      return;
    if (!fluid || touching < 8) {
      for (int l = 0; l < 8; ++l)
        if (touches[p0 + l])
          one(p0 + l);
      return;
    }
    Lanes8 const ux = s[0] - f[0], uy = s[1] - f[1], uz = s[2] - f[2];
    Lanes8 const vx = 1. - ux, vy = 1. - uy, vz = 1. - uz;
    Lanes8 w[8]; // w[k]: node k = dx + 2 dy + 4 dz of each lane's stencil
    Index8 idx[8];
    for (int k = 0; k < 8; ++k) {
      w[k] = ((k & 1) ? ux : vx) * ((k & 2) ? uy : vy) * ((k & 4) ? uz : vz);
      idx[k] = ((k & 1) ? c[0] : b[0]) + ((k & 2) ? y1 : y0) + ((k & 4) ? z1 : z0);
    }
    Lanes8 const total = ((((((w[0] + w[1]) + w[2]) + w[3]) + w[4]) + w[5]) + w[6]) + w[7];
    Lanes8 const zero = {};
    Lanes8 const inv_total = total > 1e-12 ? 1. / total : zero;
    for (int l = 0; l < 8; ++l) {
      int const p = p0 + l;
      for (int k = 0; k < 8; ++k) {
        index[8 * p + k] = idx[k][l];
        weight[8 * p + k] = w[k][l] * inv_total[l];
      }
      total_out[p] = total[l];
    }
  };
  parallel_for(n / 8, eight);
  for (int p = n / 8 * 8; p < n; ++p)
    one(p);
  // Found by the ranks its stencil touches (whose positions may differ from
  // the others'): the first rank that finds one reports its first.
  int const solid = first_index(n, [&](int p) { return !(m_stencil_total[p] > 1e-12); });
  auto const &comm = communication::Communicator::world();
  int const reporter =
      split ? comm.min(solid < n ? comm.rank() : comm.size()) : (solid < n ? 0 : comm.size());
  if (reporter < comm.size()) {
    std::ostringstream msg;
    if (comm.rank() == reporter)
      msg << "LB coupling: the particle at " << pos[solid].transpose()
          << " has no fluid node around it (it is inside a boundary)";
    throw SimulationError(comm.broadcast(msg.str(), reporter));
  }
  // The nodes of the stencils change only when a particle crosses a lattice
  // plane, and then only for a few entries: keep the numbering of the nodes
  // and give the changed entries the slots of their new nodes (new slots at
  // the end). Nodes no longer touched keep their slots (their moments are
  // computed, zeros are spread onto them); the results do not depend on the
  // numbering. A full numbering restores the cache order once the changed
  // entries since the last one reach a quarter of the slots.
  if (st.valid_nodes && m_new_index.size() == st.index.size()) {
    std::int32_t const *old_index = st.index.data();
    std::ptrdiff_t changed = 0;
    std::ptrdiff_t const count = static_cast<std::ptrdiff_t>(entries);
    if (run_parallel(count)) {
#pragma omp parallel for simd reduction(+ : changed)
      for (std::ptrdiff_t e = 0; e < count; ++e)
        changed += index[e] != old_index[e];
    } else { // no OpenMP region: even one of one thread costs a microsecond
#pragma omp simd reduction(+ : changed)
      for (std::ptrdiff_t e = 0; e < count; ++e)
        changed += index[e] != old_index[e];
    }
    if (st.changed + changed <= static_cast<std::ptrdiff_t>(st.node.size()) / 4) {
      if (changed > 0)
        update_stencil_nodes();
      st.changed += changed;
      st.valid = true;
      return;
    }
  }
  st.index.swap(m_new_index);
  st.slot.resize(entries);
  number_stencil_nodes();
  st.valid = st.valid_nodes = true;
}

std::int32_t LBFluid::stencil_local_index(std::int32_t node) const {
  Vector3i const g = lattice_node(node);
  return owns(g) ? static_cast<std::int32_t>(local_index(g)) : -1;
}

int LBFluid::face_owner(std::int32_t node) const {
  Vector3i const g = lattice_node(node);
  Vector3i r;
  bool face = false;
  for (int a = 0; a < 3; ++a) {
    r[a] = m_rank_coord[a][g[a]];
    face = face || (m_rank_grid[a] > 1 && g[a] == block_start(a, r[a]));
  }
  return face ? r[0] + m_rank_grid[0] * (r[1] + m_rank_grid[1] * r[2]) : -1;
}

void LBFluid::update_stencil_nodes() {
  Stencils &st = m_stencils;
  std::uint64_t const *fluid_bits = m_global_fluid.data();
  auto const &comm = communication::Communicator::world();
  int const ranks = comm.size(), me = comm.rank();
  for (std::size_t e = 0; e < st.index.size(); ++e) {
    std::int32_t const node = m_new_index[e];
    if (node == st.index[e])
      continue;
    st.index[e] = node;
    if (node < 0 || !is_fluid_bit(fluid_bits, node)) { // no node, or a boundary node
      st.slot[e] = 0;
      continue;
    }
    int &slot = m_node_slot[node];
    if (slot < 0) { // a node new to the stencils
      slot = static_cast<int>(st.node.size());
      st.node.push_back(node);
      st.local.push_back(stencil_local_index(node));
      st.runs.push_back(static_cast<int>(st.by_node.size()));
      st.by_node.push_back(slot);
      if (ranks > 1 && face_owner(node) == me)
        st.face.push_back(slot);
    }
    st.slot[e] = slot;
  }
}

void LBFluid::number_stencil_nodes() {
  Stencils &st = m_stencils;
  auto const entries = static_cast<std::ptrdiff_t>(st.index.size());
  std::int32_t const *index = st.index.data();
  std::uint64_t const *fluid_bits = m_global_fluid.data();
  if (m_node_slot.empty()) // allocated by the first coupled particle
    m_node_slot.assign(m_global_boundary.size(), -1);
  int *node_slot = m_node_slot.data();
  // forget the last numbering: its nodes, or all after the boundaries changed
  if (st.valid_nodes)
    parallel_for(static_cast<int>(st.node.size()) - 1,
                 [&](int s) { node_slot[st.node[s + 1]] = -1; });
  else
    std::fill(m_node_slot.begin(), m_node_slot.end(), -1);
  // Number the touched fluid nodes in the order the particles first touch
  // them: the nodes of one cell get neighbouring slots, so that the sums of
  // its particles hit the cache. Slot 0 stands for the boundary nodes
  // (weight 0): its velocity, inverse density and force are 0.
  st.node.assign(1, -1);
  for (std::ptrdiff_t e = 0; e < entries; ++e) {
    std::int32_t const node = index[e];
    if (node < 0 || !is_fluid_bit(fluid_bits, node)) { // no node, or a boundary node
      st.slot[e] = 0;
      continue;
    }
    if (node_slot[node] < 0) {
      node_slot[node] = static_cast<int>(st.node.size());
      st.node.push_back(node);
    }
    st.slot[e] = node_slot[node];
  }
  int const slots = static_cast<int>(st.node.size());
  // where each node is in this rank's block, if it is there
  st.local.resize(static_cast<std::size_t>(slots));
  st.local[0] = -1;
  parallel_for(slots - 1, [&](int s) { st.local[s + 1] = stencil_local_index(st.node[s + 1]); });
  st.by_node.resize(static_cast<std::size_t>(slots));
  std::iota(st.by_node.begin(), st.by_node.end(), 0);
  std::sort(st.by_node.begin(), st.by_node.end(),
            [local = st.local.data()](int a, int b) { return local[a] < local[b]; });
  st.first_local = static_cast<int>(
      std::find_if(st.by_node.begin(), st.by_node.end(), [&](int s) { return st.local[s] >= 0; }) -
      st.by_node.begin());
  st.runs.clear();
  for (int k = st.first_local, base = 0; k < slots; ++k)
    if (int const at = st.local[st.by_node[k]]; st.runs.empty() || at - base >= 8) {
      st.runs.push_back(k);
      base = at;
    }
  st.face.clear();
  auto const &comm = communication::Communicator::world();
  if (comm.size() > 1)
    for (int s = 1; s < slots; ++s)
      if (face_owner(st.node[s]) == comm.rank())
        st.face.push_back(s);
  st.changed = 0;
}

void LBFluid::interpolate_velocities(std::vector<Vector3d> const &pos, bool half_force,
                                     std::vector<Vector3d> &u,
                                     std::vector<double> *self_coefficient, bool every_rank) {
  build_stencils(pos);
  Stencils const &st = m_stencils;
  int const slots = static_cast<int>(st.node.size());
  m_slot_values.resize(4 * static_cast<std::size_t>(slots));
  double *values = m_slot_values.data();
  Vector3d const half_ext = half_force ? Vector3d(0.5 * m_ext_force_lu) : Vector3d::Zero();
  double const to_lu = m_params.velocity_to_lu();
  // The populations each node collides next, through one pointer per
  // direction (the layout is that of the whole loop), summed as in moments().
  std::array<double const *, Q> n_of;
  for (int i = 0; i < Q; ++i)
    n_of[i] = m_pop.data() + slot(i, 0);
  double const rho0 = m_rho0_lu;
  std::int32_t const *local = st.local.data();
  int const *by_node = st.by_node.data();
  int const first = st.first_local;
  for (int k = 0; k < first; ++k) // slot 0 and other ranks' nodes: their owners send them
    std::fill_n(values + 4 * by_node[k], 4, 0.);
  // The nodes in lattice order, a run of nodes within eight padded indices
  // at a time (Stencils::runs): the moments of the eight nodes from the run's
  // first one on, one per lane of the vectors below, from one (unaligned)
  // vector load of each population array; the run's nodes take theirs. A
  // touched cache line of populations serves about four nodes here, and
  // each run reads it once instead of once per node. The runs are sparse for
  // the hardware prefetcher: fetch the lines of the run three ahead.
  constexpr int lanes = 8, ahead = 3;
  int const *runs = st.runs.data();
  int const run_count = static_cast<int>(st.runs.size());
  // The lanes past a run read nodes that no one needs; they stay within
  // m_pop: the touched nodes are interior ones, the last of which is
  // 1 + stride_y + stride_z before the end of its array, and no direction
  // reads its last array at an offset above stride_y + stride_z - 6 (a
  // padded axis has at least 3 nodes).
  std::ptrdiff_t const last_interior = m_block.size - 2 - m_block.stride_y - m_block.stride_z;
  for (int i = 0; i < Q; ++i)
    if (n_of[i] + last_interior + lanes > m_pop.data() + m_pop.size())
      throw std::logic_error("LBFluid::interpolate_velocities: a run would read past the lattice");
  parallel_for(run_count, [&](int r) {
    int const k0 = runs[r], k1 = r + 1 < run_count ? runs[r + 1] : slots;
    if (r + ahead < run_count)
      if (std::int32_t const at = local[by_node[runs[r + ahead]]]; at >= 0)
        for (int i = 0; i < Q; ++i) {
          __builtin_prefetch(n_of[i] + at);
          __builtin_prefetch(n_of[i] + at + lanes - 1);
        }
    std::int32_t const base = local[by_node[k0]];
    if (base < 0) { // another rank's node appended since the numbering
      std::fill_n(values + 4 * by_node[k0], 4, 0.);
      return;
    }
    Lanes8 n[Q];
    for (int i = 0; i < Q; ++i)
      std::memcpy(&n[i], n_of[i] + base, sizeof(Lanes8));
    auto const [rho, jx, jy, jz] = node_moments(n, rho0);
    Lanes8 const inv_rho = 1. / rho;
    Lanes8 const f = inv_rho / to_lu;
    Lanes8 const ux = (jx + half_ext[0]) * f, uy = (jy + half_ext[1]) * f,
                 uz = (jz + half_ext[2]) * f;
    for (int k = k0; k < k1; ++k) {
      int const l = local[by_node[k]] - base;
      double *const out = values + 4 * by_node[k];
      out[0] = ux[l], out[1] = uy[l], out[2] = uz[l], out[3] = inv_rho[l];
    }
  });
  // Each rank interpolates at the positions it answers for. Their stencils
  // reach beyond its block only into the first layers of the next blocks:
  // the owners of those nodes send their values to the others, with the
  // node (each rank numbers only the nodes its particles touch). Every node
  // that another rank needs is among its owner's: the particle touches both.
  auto const &comm = communication::Communicator::world();
  if (comm.size() > 1) {
    m_face_send.clear();
    for (int s : st.face) {
      m_face_send.insert(m_face_send.end(), values + 4 * s, values + 4 * s + 4);
      m_face_send.push_back(st.node[s]); // exact: an int32 in a double
    }
    std::vector<double> const faces = comm.concatenate(m_face_send);
    int const *node_slot = m_node_slot.data();
    for (std::size_t at = 0; at < faces.size(); at += 5) // (its own: the same values)
      if (int const s = node_slot[static_cast<std::int32_t>(faces[at + 4])]; s > 0)
        std::copy_n(faces.data() + at, 4, values + 4 * s);
  }
  int const n = static_cast<int>(pos.size());
  u.resize(pos.size());
  if (self_coefficient)
    self_coefficient->resize(pos.size());
  int const *slot_of = st.slot.data();
  double const *weight = st.weight.data();
  int const *owner = st.owner.data();
  int const me = comm.rank();
  parallel_for(n, [&](int p) {
    if (owner[p] != me) { // another rank's: -0, the identity of a sum over the ranks
      u[p] = Vector3d::Constant(-0.);
      if (self_coefficient)
        (*self_coefficient)[p] = -0.;
      return;
    }
    Row4 v = {0., 0., 0., 0.}; // lane 3 unused: the four lanes make one vector
    double self = 0.;
    for (int e = 8 * p; e < 8 * p + 8; ++e) {
      double const w = weight[e];
      Row4 const node = *reinterpret_cast<Row4 const *>(values + 4 * slot_of[e]);
      v += w * node;
      self += w * w * node[3];
    }
    u[p] = Vector3d(v[0], v[1], v[2]);
    if (self_coefficient) // rho_lu = rho a^3, the fluid mass of a node's cell
      (*self_coefficient)[p] = self;
  });
  if (every_rank && comm.size() > 1) {
    comm.share_owned(u.data(), u.size(), owner);
    if (self_coefficient) // exact: one rank's value and -0s
      comm.sum(self_coefficient->data(), self_coefficient->size());
  }
}

void LBFluid::spread_forces(std::vector<Vector3d> const &forces) {
  if (!m_stencils.valid)
    throw std::logic_error(
        "LBFluid.spread_forces: no stencils (call interpolate_velocities first)");
  require(forces.size() * 8 == m_stencils.index.size(), "LBFluid.spread_forces", "forces",
          "one per position of the last interpolate_velocities()", forces.size());
  if (forces.empty())
    return;
  Stencils const &st = m_stencils;
  double const a = m_params.agrid;
  double const to_lu = m_params.force_density_to_lu();
  allocate_force_field();
  int const n = static_cast<int>(forces.size());
  int const slots = static_cast<int>(st.node.size());
  // Every node sums its contributions in particle order, from 0, whatever the
  // number of threads: each thread takes a range of slots, goes through all
  // entries in order and adds those of its slots. Then the sums are added to
  // the force field, slot by slot.
  m_slot_f.resize(4 * static_cast<std::size_t>(slots)); // x, y, z and a padding lane
  double *slot_f = m_slot_f.data();
  int const *slot_of = st.slot.data();
  double const *weight = st.weight.data();
  double const *force_of = forces.data()->data(); // three contiguous doubles each
  double const a3 = a * a * a;
  char const *touches = st.touches.data(); // the others add nothing to this rank's nodes
  auto const add_range = [=](int lo, int hi) {
    std::fill(slot_f + 4 * static_cast<std::ptrdiff_t>(lo),
              slot_f + 4 * static_cast<std::ptrdiff_t>(hi), 0.);
    for (int p = 0; p < n; ++p) {
      if (!touches[p])
        continue;
      double const *const fp = force_of + 3 * p; // as a force density in lattice units
      Row4 const f = {fp[0] / a3 * to_lu, fp[1] / a3 * to_lu, fp[2] / a3 * to_lu, 0.};
      for (int e = 8 * p; e < 8 * p + 8; ++e) {
        int const s = slot_of[e];
        if (s < lo || s >= hi)
          continue;
        Row4 *const sum = reinterpret_cast<Row4 *>(slot_f + 4 * s);
        *sum += weight[e] * f; // lane by lane, as the four scalar operations did
      }
    }
  };
  int const parts = run_parallel(slots) ? omp_get_max_threads() : 1;
  if (parts == 1) {
    add_range(0, slots);
  } else {
#pragma omp parallel for schedule(static) num_threads(parts)
    for (int t = 0; t < parts; ++t)
      add_range(static_cast<int>(static_cast<long long>(slots) * t / parts),
                static_cast<int>(static_cast<long long>(slots) * (t + 1) / parts));
  }
  // The sums into the force field, a run of nodes at a time (Stencils::runs:
  // from first_local on, so without slot 0; another rank's node appended
  // since the numbering is a run of its own, skipped): the runs are sparse,
  // so fetch the force lines of the run three ahead.
  std::ptrdiff_t const stride = m_block.size;
  double *const force = m_force.data();
  std::int32_t const *local = st.local.data();
  int const *by_node = st.by_node.data();
  int const *runs = st.runs.data();
  int const run_count = static_cast<int>(st.runs.size());
  constexpr int ahead = 3;
  parallel_for(run_count, [=](int r) {
    if (r + ahead < run_count)
      if (std::int32_t const at = local[by_node[runs[r + ahead]]]; at >= 0)
        for (int c = 0; c < 3; ++c) {
          __builtin_prefetch(force + c * stride + at, 1);
          __builtin_prefetch(force + c * stride + at + 7, 1);
        }
    int const end = r + 1 < run_count ? runs[r + 1] : slots;
    for (int k = runs[r]; k < end; ++k) {
      int const s = by_node[k];
      std::ptrdiff_t const idx = local[s];
      if (idx < 0) // another rank's node appended since the numbering
        continue;
      for (int c = 0; c < 3; ++c)
        force[c * stride + idx] += slot_f[4 * s + c];
    }
  });
  m_force_active = true;
}

LBFluid::RawState LBFluid::raw_state() const {
  require_one_rank("raw_state (checkpoints)");
  RawState state;
  state.populations.assign(m_pop.begin(), m_pop.end());
  state.force.assign(m_force.begin(), m_force.end());
  state.force_active = m_force_active;
  state.reversed = m_reversed;
  state.steps = m_steps;
  return state;
}

void LBFluid::set_raw_state(RawState const &state) {
  require_one_rank("set_raw_state (checkpoints)");
  require(state.populations.size() == m_pop.size(), "LBFluid", "populations",
          ("a state of this lattice (" + std::to_string(m_pop.size()) + " values)").c_str(),
          state.populations.size());
  std::size_t const force_size = 3 * static_cast<std::size_t>(m_block.size);
  require(state.force.empty() || state.force.size() == force_size, "LBFluid", "force",
          ("none or a state of this lattice (" + std::to_string(force_size) + " values)").c_str(),
          state.force.size());
  require(state.force_active <= !state.force.empty(), "LBFluid", "force",
          "present when it is active", "none");
  std::copy(state.populations.begin(), state.populations.end(), m_pop.begin());
  if (state.force.empty()) {
    m_force.clear();
    m_force.shrink_to_fit();
  } else {
    allocate_force_field();
    std::copy(state.force.begin(), state.force.end(), m_force.begin());
  }
  m_force_active = state.force_active;
  m_reversed = state.reversed;
  m_steps = state.steps;
}

template <typename F> void LBFluid::for_each_node_of_block(int rank, F &&f) const {
  Vector3i const at(rank % m_rank_grid[0], rank / m_rank_grid[0] % m_rank_grid[1],
                    rank / (m_rank_grid[0] * m_rank_grid[1]));
  Vector3i first, end;
  for (int a = 0; a < 3; ++a)
    first[a] = block_start(a, at[a]), end[a] = block_start(a, at[a] + 1);
  for (int z = first[2]; z < end[2]; ++z)
    for (int y = first[1]; y < end[1]; ++y)
      for (int x = first[0]; x < end[0]; ++x)
        f(x + static_cast<std::ptrdiff_t>(m_shape[0]) *
                  (y + static_cast<std::ptrdiff_t>(m_shape[1]) * z));
}

void LBFluid::gather_nodes_to_root(int per_node, NodeFill const &fill, NodePut const &put) const {
  // Rank 0 puts its nodes' values, the others send theirs (in the order of
  // for_each_owned_node()), which rank 0 puts: no rank but 0 holds more than
  // its block.
  auto const &comm = communication::Communicator::world();
  bool const root = comm.rank() == 0;
  std::vector<double> values(static_cast<std::size_t>(per_node)), block;
  if (!root)
    block.reserve(values.size() * m_block.n.prod());
  for_each_owned_node([&](std::ptrdiff_t g, std::ptrdiff_t) {
    Vector3i const node = lattice_node(g);
    fill(node, values.data());
    if (root)
      put(g, values.data());
    else
      block.insert(block.end(), values.begin(), values.end());
  });
  std::vector<double> const others = comm.gather_to_root(block); // rank 0 sends nothing
  double const *from = others.data();
  for (int r = 1; r < comm.size() && root; ++r)
    for_each_node_of_block(r, [&](std::ptrdiff_t g) {
      put(g, from);
      from += per_node;
    });
}

LBFluid::RawState LBFluid::lattice_state() const {
  auto const &comm = communication::Communicator::world();
  auto const nodes = static_cast<std::ptrdiff_t>(m_global_boundary.size());
  bool const force = comm.any(!m_force.empty());
  RawState state;
  state.force_active = comm.any(m_force_active);
  state.reversed = m_reversed;
  state.steps = m_steps;
  if (comm.rank() == 0) {
    state.populations.assign(Q * static_cast<std::size_t>(nodes), 0.);
    if (force)
      state.force.assign(3 * static_cast<std::size_t>(nodes), 0.);
  }
  // per node: the 19 values it collides next, and the 3 of its force
  gather_nodes_to_root(
      Q + (force ? 3 : 0),
      [&](Vector3i const &node, double *out) {
        std::ptrdiff_t const idx = owned_index(node);
        Populations const n = gather(idx);
        std::copy(n.begin(), n.end(), out);
        for (int k = 0; k < 3 && force; ++k)
          out[Q + k] = m_force.empty() ? 0. : m_force[k * m_block.size + idx];
      },
      [&](std::ptrdiff_t g, double const *values) {
        for (int i = 0; i < Q; ++i)
          state.populations[i * nodes + g] = values[i];
        for (int k = 0; k < 3 && force; ++k)
          state.force[k * nodes + g] = values[Q + k];
      });
  return state;
}

void LBFluid::set_lattice_state(RawState const &state) {
  set_lattice_state(LatticeStateView{state.populations.data(), state.populations.size(),
                                     state.force.data(), state.force.size(), state.force_active,
                                     state.reversed, state.steps});
}

void LBFluid::set_lattice_state(LatticeStateView const &state) {
  auto const &comm = communication::Communicator::world();
  auto const nodes = static_cast<std::ptrdiff_t>(m_global_boundary.size());
  // Rank 0 checks its arrays and tells every rank the outcome (a rank left
  // waiting for its block would hang)
  std::string error;
  if (comm.rank() == 0) {
    try {
      require(state.populations_size == Q * static_cast<std::size_t>(nodes), "LBFluid",
              "populations",
              ("19 values per node of this lattice (" + std::to_string(Q * nodes) + ")").c_str(),
              state.populations_size);
      require(
          state.force_size == 0 || state.force_size == 3 * static_cast<std::size_t>(nodes),
          "LBFluid", "force",
          ("none or 3 values per node of this lattice (" + std::to_string(3 * nodes) + ")").c_str(),
          state.force_size);
      require(state.force_active <= (state.force_size > 0), "LBFluid", "force",
              "present when it is active", "none");
    } catch (std::invalid_argument const &e) {
      error = e.what();
    }
  }
  error = comm.broadcast(error, 0);
  if (!error.empty())
    throw std::invalid_argument(error);
  bool const force = comm.any(comm.rank() == 0 && state.force_size > 0);
  m_reversed = state.reversed;
  if (force) {
    m_force.assign(3 * static_cast<std::size_t>(m_block.size), 0.);
  } else {
    m_force.clear();
    m_force.shrink_to_fit();
  }
  // Every slot of a rank's nodes holds n_i of one node: its own (natural
  // state), or of its downstream neighbour x + c_i in slot opp(i) (reversed,
  // see slot()); the ghost slots and the bounce-back links are derived from
  // those, as after a step. Rank 0 takes the values of each node (19, and 3
  // of the force) from the state and sends every other rank those of its
  // block, one rank after the other: no rank but 0 holds more than its block.
  int const per_node = Q + (force ? 3 : 0);
  auto const values_of = [&](std::ptrdiff_t g, double *out) {
    Vector3i const node = lattice_node(g);
    for (int i = 0; i < Q; ++i) {
      std::ptrdiff_t value_of = g;
      if (m_reversed) {
        Vector3i const down(fold(node[0] + c[i][0], m_shape[0]),
                            fold(node[1] + c[i][1], m_shape[1]),
                            fold(node[2] + c[i][2], m_shape[2]));
        value_of =
            down[0] + m_shape[0] * (down[1] + static_cast<std::ptrdiff_t>(m_shape[1]) * down[2]);
      }
      out[i] = state.populations[i * nodes + value_of];
    }
    for (int k = 0; k < 3 && force; ++k)
      out[Q + k] = state.force[k * nodes + g];
  };
  auto const take = [&](double const *values, std::ptrdiff_t idx) {
    for (int i = 0; i < Q; ++i)
      m_pop[(m_reversed ? opposite[i] : i) * m_block.size + idx] = values[i];
    for (int k = 0; k < 3 && force; ++k)
      m_force[k * m_block.size + idx] = values[Q + k];
  };
  std::vector<double> block;
  double values[Q + 3];
  if (comm.rank() == 0) {
    for (int r = 1; r < comm.size(); ++r) {
      block.clear();
      for_each_node_of_block(r, [&](std::ptrdiff_t g) {
        values_of(g, values);
        block.insert(block.end(), values, values + per_node);
      });
      comm.send(block.data(), block.size(), r);
    }
    for_each_owned_node([&](std::ptrdiff_t g, std::ptrdiff_t idx) {
      values_of(g, values);
      take(values, idx);
    });
  } else {
    block.resize(static_cast<std::size_t>(per_node) * m_block.n.prod());
    comm.receive(block.data(), block.size(), 0);
    double const *from = block.data();
    for_each_owned_node([&](std::ptrdiff_t, std::ptrdiff_t idx) {
      take(from, idx);
      from += per_node;
    });
  }
  m_force_active = state.force_active;
  m_steps = state.steps;
  // In a natural state (after a step from a reversed one) the links read
  // what that step pushed into ghost slots across the block edges; after the
  // fold those slots held copies of the neighbour's edge layer, which
  // fill_ghosts() makes again (a ghost slot that received a link's reflected
  // value instead is never read). A reversed state reads its ghosts as
  // fill_ghosts() leaves them.
  fill_ghosts();
  apply_boundary_links();
}

double LBFluid::total_mass() const {
  Vector3i const &n = m_block.n;
  double mass = 0.;
  for (int z = 0; z < n[2]; ++z)
    for (int y = 0; y < n[1]; ++y)
      for (int x = 0; x < n[0]; ++x) {
        std::ptrdiff_t const idx = m_block.interior_index({x, y, z});
        if (is_fluid(idx))
          mass += moments(idx).first;
      }
  communication::Communicator::world().sum(&mass, 1);
  return mass;
}

Vector3d LBFluid::total_momentum() const {
  Vector3i const &n = m_block.n;
  Vector3d p = Vector3d::Zero();
  for (int z = 0; z < n[2]; ++z)
    for (int y = 0; y < n[1]; ++y)
      for (int x = 0; x < n[0]; ++x) {
        std::ptrdiff_t const idx = m_block.interior_index({x, y, z});
        if (is_fluid(idx))
          p += moments(idx).second + 0.5 * node_force_lu(idx);
      }
  communication::Communicator::world().sum(p.data(), 3);
  return p * m_params.agrid / m_params.tau;
}

template bool LBFluid::stream_collide<true, true>();
template bool LBFluid::stream_collide<true, false>();
template bool LBFluid::stream_collide<false, true>();
template bool LBFluid::stream_collide<false, false>();

} // namespace cellflow::lb
