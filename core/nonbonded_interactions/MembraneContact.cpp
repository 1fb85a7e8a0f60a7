#include "nonbonded_interactions/MembraneContact.hpp"

#include "communication/Communicator.hpp"
#include "utils/errors.hpp"
#include "utils/parallel.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <sstream>
#include <string>
#include <utility>

namespace cellflow::nonbonded {

namespace {
// The two nearest-point routines are inlined wherever they are called (the
// search calls them too): the contraction of their products into fused
// multiply-adds, and so the last bit of a contact force, depends on it; as
// inlined, the contact forces are those of earlier builds bit for bit.

/// Barycentric weights of the point of triangle (a, b, c) nearest to x
/// (Ericson, Real-Time Collision Detection, 5.1.5); @p interior is set when
/// that point lies inside the triangle, not on an edge or a corner.
[[gnu::always_inline]] inline Vector3d nearest_on_triangle(Vector3d const &x, Vector3d const &a,
                                                           Vector3d const &b, Vector3d const &c,
                                                           bool &interior) {
  interior = false;
  Vector3d const ab = b - a, ac = c - a, ax = x - a;
  double const d1 = ab.dot(ax), d2 = ac.dot(ax);
  if (d1 <= 0. && d2 <= 0.)
    return {1., 0., 0.};
  Vector3d const bx = x - b;
  double const d3 = ab.dot(bx), d4 = ac.dot(bx);
  if (d3 >= 0. && d4 <= d3)
    return {0., 1., 0.};
  double const vc = d1 * d4 - d3 * d2;
  if (vc <= 0. && d1 >= 0. && d3 <= 0.) {
    double const v = d1 / (d1 - d3);
    return {1. - v, v, 0.};
  }
  Vector3d const cx = x - c;
  double const d5 = ab.dot(cx), d6 = ac.dot(cx);
  if (d6 >= 0. && d5 <= d6)
    return {0., 0., 1.};
  double const vb = d5 * d2 - d1 * d6;
  if (vb <= 0. && d2 >= 0. && d6 <= 0.) {
    double const w = d2 / (d2 - d6);
    return {1. - w, 0., w};
  }
  double const va = d3 * d6 - d5 * d4;
  if (va <= 0. && d4 - d3 >= 0. && d5 - d6 >= 0.) {
    double const w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return {0., 1. - w, w};
  }
  interior = true;
  double const inv = 1. / (va + vb + vc);
  double const v = vb * inv, w = vc * inv;
  return {1. - v - w, v, w};
}
/// Nearest points of segments p1-q1 and p2-q2: p1 + s (q1 - p1) and
/// p2 + t (q2 - p2) (Ericson 5.1.9, for segments of non-zero length).
[[gnu::always_inline]] inline std::pair<double, double> nearest_on_segments(Vector3d const &p1,
                                                                            Vector3d const &q1,
                                                                            Vector3d const &p2,
                                                                            Vector3d const &q2) {
  Vector3d const d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  double const a = d1.dot(d1), e = d2.dot(d2), f = d2.dot(r), c = d1.dot(r), b = d1.dot(d2);
  double const denom = a * e - b * b; // >= 0; 0 for parallel segments
  double s = denom > 1e-12 * a * e ? std::clamp((b * f - c * e) / denom, 0., 1.) : 0.;
  double t = (b * s + f) / e;
  if (t < 0.) {
    t = 0.;
    s = std::clamp(-c / a, 0., 1.);
  } else if (t > 1.) {
    t = 1.;
    s = std::clamp((b - c) / a, 0., 1.);
  }
  return {s, t};
}

/// Distance from x to triangle (a, b, c).
double distance_to_triangle(Vector3d const &x, Vector3d const &a, Vector3d const &b,
                            Vector3d const &c) {
  bool interior = false;
  Vector3d const w = nearest_on_triangle(x, a, b, c, interior);
  return (x - (w[0] * a + w[1] * b + w[2] * c)).norm();
}

/// Distance between segments p1-q1 and p2-q2 (of non-zero length).
double distance_between_segments(Vector3d const &p1, Vector3d const &q1, Vector3d const &p2,
                                 Vector3d const &q2) {
  auto const [s, t] = nearest_on_segments(p1, q1, p2, q2);
  return ((p1 + s * (q1 - p1)) - (p2 + t * (q2 - p2))).norm();
}

/// A cell list of points (the centres of triangles or edges) in the box
/// [lo, hi] where two cells' pieces can meet (the other cell shifted to the
/// image nearest to this one, so no periodic wrap), with bins at least
/// @p width wide: a grid the size of that overlap, not of the whole box.
class Bins {
public:
  Bins(std::vector<Vector3d> const &centres, double width, Vector3d const &lo, Vector3d const &hi)
      : m_lo(lo) {
    for (int d = 0; d < 3; ++d) {
      double const extent = hi[d] - lo[d];
      m_n[d] = static_cast<int>(std::clamp(std::floor(extent / width), 1., 256.));
      m_scale[d] = extent > 0. ? m_n[d] / extent : 0.;
    }
    int const n = static_cast<int>(centres.size());
    std::vector<int> bin(static_cast<std::size_t>(n));
    m_start.assign(static_cast<std::size_t>(m_n[0]) * m_n[1] * m_n[2] + 1, 0);
    for (int k = 0; k < n; ++k) {
      auto const c = coords(centres[k]);
      bin[k] = flat(c[0], c[1], c[2]);
      ++m_start[bin[k] + 1];
    }
    for (std::size_t b = 0; b + 1 < m_start.size(); ++b)
      m_start[b + 1] += m_start[b];
    m_items.resize(static_cast<std::size_t>(n));
    std::vector<int> fill(m_start.begin(), m_start.end() - 1);
    for (int k = 0; k < n; ++k) // in index order within each bin
      m_items[fill[bin[k]]++] = k;
  }
  /// Calls f(k) for every point in the bins around @p x.
  template <typename F> void near(Vector3d const &x, F f) const {
    auto const c = coords(x);
    for (int bx = std::max(c[0] - 1, 0); bx <= std::min(c[0] + 1, m_n[0] - 1); ++bx)
      for (int by = std::max(c[1] - 1, 0); by <= std::min(c[1] + 1, m_n[1] - 1); ++by)
        for (int bz = std::max(c[2] - 1, 0); bz <= std::min(c[2] + 1, m_n[2] - 1); ++bz) {
          int const b = flat(bx, by, bz);
          for (int e = m_start[b]; e < m_start[b + 1]; ++e)
            f(m_items[e]);
        }
  }

private:
  std::array<int, 3> coords(Vector3d const &x) const {
    std::array<int, 3> c;
    for (int d = 0; d < 3; ++d) { // points outside [lo, hi] go to the edge bins
      double const u = std::floor((x[d] - m_lo[d]) * m_scale[d]);
      c[d] = static_cast<int>(std::clamp(u, 0., m_n[d] - 1.));
    }
    return c;
  }
  int flat(int x, int y, int z) const { return (x * m_n[1] + y) * m_n[2] + z; }

  Vector3d m_lo, m_scale; ///< bins per length along each axis
  std::array<int, 3> m_n;
  std::vector<int> m_start, m_items;
};

/// Edge candidates per batch of the vectorised pre-test.
constexpr int edge_batch = 64;

[[noreturn]] void crossed(int i, int cell, int other, double d, char const *how) {
  std::ostringstream msg;
  msg << "particle " << i << " (cell " << cell << ") " << how << " of cell " << other
      << " (distance " << d
      << "): the membrane contact did not hold it off; reduce the time step or strengthen the "
         "contact";
  throw SimulationError(msg.str());
}
} // namespace

void MembraneContacts::set(int t1, int t2, SoftSphere const &ia) {
  require(t1 >= 0 && t2 >= 0, "membrane_contact", "types", "two types >= 0", std::min(t1, t2));
  m_pairs.insert_or_assign(std::minmax(t1, t2), ia);
  m_valid = false;
}

std::optional<SoftSphere> MembraneContacts::get(int t1, int t2) const {
  auto const it = m_pairs.find(std::minmax(t1, t2));
  return it == m_pairs.end() ? std::nullopt : std::optional<SoftSphere>(it->second);
}

double MembraneContacts::max_range() const {
  double range = 0.;
  for (auto const &entry : m_pairs)
    range = std::max(range, entry.second.range());
  return range;
}

void MembraneContacts::set_skin(double skin) {
  require(std::isfinite(skin), "cell_system", "skin", ">= 0 (or negative for the default)", skin);
  m_skin = skin;
  m_valid = false;
}

bool MembraneContacts::candidates_are_current(Particles const &p,
                                              std::vector<oif::Cell> const &cells) const {
  if (!m_valid || m_built_cells.size() != cells.size())
    return false;
  for (std::size_t id = 0; id < cells.size(); ++id)
    if (m_built_cells[id] != cells[id].first_particle)
      return false;
  if (p.pos.size() != m_built_at.size())
    return false;
  int const n = static_cast<int>(cells.size());
  if (m_allowance.empty()) // fewer than two cells, or no contact
    return true;
  // Each cell's displacement since the search: its mean t, and the largest
  // deviation r of a node from it. A point of a piece (at fixed barycentric
  // or edge coordinates) of cell A has moved by t_A + (at most r_A), so the
  // distance between pieces of A and B has changed by at most
  // |t_A - t_B| + r_A + r_B: cells that flow along together keep their list.
  m_drift.resize(cells.size());
  m_spread.resize(cells.size());
  parallel_for(n, [&](int id) {
    int const first = cells[id].first_particle, count = cells[id].type->mesh().n_nodes();
    Vector3d sum = Vector3d::Zero();
    for (int i = first; i < first + count; ++i)
      sum += p.pos[i] - m_built_at[i];
    Vector3d const t = sum / count;
    double r2 = 0.;
    for (int i = first; i < first + count; ++i)
      r2 = std::max(r2, (p.pos[i] - m_built_at[i] - t).squaredNorm());
    m_drift[id] = t;
    m_spread[id] = std::sqrt(r2);
  });
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b)
      if ((m_drift[a] - m_drift[b]).norm() + m_spread[a] + m_spread[b] >
          m_allowance[static_cast<std::size_t>(a) * n + b])
        return false;
  return true;
}

template <typename IaOf>
void MembraneContacts::share_search(int begin, int end, IaOf const &ia_of) const {
  auto const &comm = *m_comm;
  if (comm.size() == 1)
    return;
  // Per cell: the time its search took, the four counts, then the pairs
  // (cell, other, shift), the node candidates, the near triangles and the
  // edge candidates, as doubles (the ids are exact in a double); the ranks'
  // shares are joined in rank order, which is cell order.
  std::vector<double> local;
  for (int ca = begin; ca < end; ++ca) {
    Found const &f = m_found[ca];
    local.push_back(m_search_seconds[ca]);
    for (std::size_t count :
         {f.pairs.size(), f.nodes.size(), f.near_triangles.size(), f.edges.size()})
      local.push_back(static_cast<double>(count));
    for (auto const &q : f.pairs)
      local.insert(local.end(), {static_cast<double>(q.cell), static_cast<double>(q.other),
                                 q.shift[0], q.shift[1], q.shift[2]});
    for (auto const &q : f.nodes)
      local.insert(local.end(), {static_cast<double>(q.node), static_cast<double>(q.begin),
                                 static_cast<double>(q.end), static_cast<double>(q.pair)});
    for (auto const &t : f.near_triangles)
      local.insert(local.end(), t.begin(), t.end());
    for (auto const &e : f.edges)
      local.insert(local.end(), {static_cast<double>(e.a[0]), static_cast<double>(e.a[1]),
                                 static_cast<double>(e.b[0]), static_cast<double>(e.b[1]),
                                 static_cast<double>(e.pair)});
  }
  std::vector<double> const all = comm.concatenate(local);
  double const *v = all.data();
  auto const next = [&] { return static_cast<int>(*v++); };
  for (std::size_t ca = 0; ca < m_found.size(); ++ca) {
    Found &f = m_found[ca];
    m_search_seconds[ca] = *v++;
    std::size_t const counts[4] = {static_cast<std::size_t>(v[0]), static_cast<std::size_t>(v[1]),
                                   static_cast<std::size_t>(v[2]), static_cast<std::size_t>(v[3])};
    v += 4;
    f.pairs.resize(counts[0]);
    for (auto &q : f.pairs) {
      q.cell = next(), q.other = next();
      q.shift = Vector3d(v[0], v[1], v[2]);
      v += 3;
      q.ia = ia_of(q.cell, q.other);
    }
    f.nodes.resize(counts[1]);
    for (auto &q : f.nodes)
      q.node = next(), q.begin = next(), q.end = next(), q.pair = next();
    f.near_triangles.resize(counts[2]);
    for (auto &t : f.near_triangles)
      t[0] = next(), t[1] = next(), t[2] = next();
    f.edges.resize(counts[3]);
    for (auto &e : f.edges)
      e.a[0] = next(), e.a[1] = next(), e.b[0] = next(), e.b[1] = next(), e.pair = next();
  }
}

std::pair<int, int> MembraneContacts::search_share(int n_cells) const {
  auto const &comm = *m_comm;
  if (comm.size() == 1 || m_search_seconds.size() != static_cast<std::size_t>(n_cells))
    return comm.share(n_cells); // the first search: equal numbers of cells
  // Contiguous cells of about equal total time in the last search (the same
  // times on every rank, so the same shares). Equal numbers of cells are not
  // equal work: cell A searches the edges of the cells B > A only, so the
  // first cells take longer (on 2 ranks, 46 cells of blood in a tube: 2.7x).
  // The candidates do not depend on the shares.
  double total = 0.;
  for (double t : m_search_seconds)
    total += t;
  auto const first_of = [&](int r) {
    if (r == 0)
      return 0;
    if (r == comm.size())
      return n_cells;
    double const from = total * r / comm.size();
    double before = 0.;
    int ca = 0;
    while (ca < n_cells && before < from)
      before += m_search_seconds[ca++];
    return ca;
  };
  return {first_of(comm.rank()), first_of(comm.rank() + 1)};
}

void MembraneContacts::find_candidates(Particles const &p, std::vector<oif::Cell> const &cells,
                                       Vector3d const &box) const {
  m_cell_pairs.clear();
  m_node_candidates.clear();
  m_near_triangles.clear();
  m_edge_candidates.clear();
  m_built_at = p.pos;
  m_built_cells.clear();
  for (auto const &c : cells)
    m_built_cells.push_back(c.first_particle);
  m_built_skin = skin();
  m_valid = true;
  ++m_searches;
  m_allowance.clear();
  double const range = max_range();
  int const n_cells = static_cast<int>(cells.size());
  if (range <= 0. || n_cells < 2)
    return;
  // dense table of the interactions by the types present
  int types = 0;
  for (int t : p.type)
    types = std::max(types, t + 1);
  std::vector<SoftSphere const *> table(static_cast<std::size_t>(types) * types, nullptr);
  for (auto const &[k, ia] : m_pairs)
    if (k.second < types)
      table[k.first * types + k.second] = table[k.second * types + k.first] = &ia;
  // Broad phase: the bounding box of each cell (a cell's nodes are unfolded,
  // contiguous in space), and the largest reach of a triangle from its
  // centroid and of an edge from its midpoint.
  struct Box {
    Vector3d lo, hi;
  };
  std::vector<Box> boxes(static_cast<std::size_t>(n_cells));
  double reach = 0.;
  for (int id = 0; id < n_cells; ++id) {
    auto const &mesh = cells[id].type->mesh();
    int const first = cells[id].first_particle, n = mesh.n_nodes();
    Vector3d lo = p.pos[first], hi = lo;
    for (int k = 1; k < n; ++k) {
      lo = lo.cwiseMin(p.pos[first + k]);
      hi = hi.cwiseMax(p.pos[first + k]);
    }
    boxes[id] = {lo, hi};
    for (auto const &e : mesh.edges())
      reach = std::max(reach, (p.pos[first + e.b] - p.pos[first + e.c]).norm());
  }
  // How far two cells may move relative to each other before the search is
  // due (see candidates_are_current): the skin, or more for cells whose
  // bounding boxes are further than range + skin apart. The distance between
  // the boxes, axis by axis at the nearest image, bounds the distance between
  // any piece of A and any image of a piece of B from below.
  m_allowance.assign(static_cast<std::size_t>(n_cells) * n_cells,
                     std::numeric_limits<double>::infinity());
  // Pairs of two cells that this rank does not own act on no cell of its own.
  auto const acts = [&](int ca, int cb) { return m_own.empty() || m_own[ca] || m_own[cb]; };
  for (int ca = 0; ca < n_cells; ++ca)
    for (int cb = ca + 1; cb < n_cells; ++cb)
      if (acts(ca, cb) &&
          table[p.type[cells[ca].first_particle] * types + p.type[cells[cb].first_particle]]) {
        Vector3d const centres = 0.5 * (boxes[cb].lo + boxes[cb].hi - boxes[ca].lo - boxes[ca].hi);
        Vector3d const halves = 0.5 * (boxes[ca].hi - boxes[ca].lo + boxes[cb].hi - boxes[cb].lo);
        double const gap = (minimum_image(centres, box).cwiseAbs() - halves).cwiseMax(0.).norm();
        m_allowance[static_cast<std::size_t>(ca) * n_cells + cb] =
            std::max(m_built_skin, gap - range);
      }
  // A candidate is a piece pair less than range + skin apart now: while the
  // list holds, no two pieces move relative to each other by more than the
  // skin (candidates_are_current), so the pairs further apart cannot come
  // within range. The margin of 1e-9 range covers the round-off between this
  // distance and the contact's own. Cheaper tests come first, each keeping
  // all such pairs: a node within range + skin of a triangle is within
  // range + skin + r of its centroid (r: its largest centroid-corner
  // distance), and two edges have midpoints within range + skin + h1 + h2
  // (their half lengths); the bins and bounding boxes use the longest edge,
  // which bounds r and h1 + h2 (and twice the skin, as before).
  double const margin = range + reach + 2. * m_built_skin;
  double const exact_within = range * (1. + 1e-9) + m_built_skin;
  auto const nodes_of = [&](int id) {
    return std::pair<int, int>{cells[id].first_particle,
                               cells[id].first_particle + cells[id].type->mesh().n_nodes()};
  };
  // Each cell A finds its own candidates (on the threads, A by A), and the
  // lists are joined in the order of A: the same lists on any number of threads.
  auto const search = [&](int ca, Found &out, Scratch &scratch) {
    out.pairs.clear();
    out.nodes.clear();
    out.near_triangles.clear();
    out.edges.clear();
    for (int cb = 0; cb < n_cells; ++cb) {
      if (ca == cb || !acts(ca, cb))
        continue;
      int const ta = p.type[cells[ca].first_particle], tb = p.type[cells[cb].first_particle];
      auto const *ia = table[ta * types + tb];
      if (!ia)
        continue;
      // B shifted to its image nearest to A
      Vector3d const ca_centre = 0.5 * (boxes[ca].lo + boxes[ca].hi);
      Vector3d const cb_centre = 0.5 * (boxes[cb].lo + boxes[cb].hi);
      Vector3d const shift = minimum_image(cb_centre - ca_centre, box) - (cb_centre - ca_centre);
      Vector3d const lo = boxes[ca].lo.cwiseMax(boxes[cb].lo + shift) - Vector3d::Constant(margin);
      Vector3d const hi = boxes[ca].hi.cwiseMin(boxes[cb].hi + shift) + Vector3d::Constant(margin);
      if ((lo.array() > hi.array()).any())
        continue; // the boxes, grown by the margin, do not overlap
      int const pair = static_cast<int>(out.pairs.size());
      out.pairs.push_back({ca, cb, shift, ia});
      auto const in_overlap = [&](Vector3d const &x) {
        return (x.array() >= lo.array()).all() && (x.array() <= hi.array()).all();
      };
      auto const at_b = [&](int i) -> Vector3d { return p.pos[i] + shift; };
      auto const [a_begin, a_end] = nodes_of(ca);
      int const b_first = cells[cb].first_particle;
      auto const &mesh_b = cells[cb].type->mesh();

      // --- nodes of A against the triangles of B --------------------------
      scratch.triangles.clear();
      scratch.centres.clear();
      scratch.radii.clear();
      for (auto const &t : mesh_b.triangles()) {
        Vector3d const u = at_b(b_first + t[0]), v = at_b(b_first + t[1]), w = at_b(b_first + t[2]);
        Vector3d const centroid = (u + v + w) / 3.;
        if (in_overlap(centroid)) {
          scratch.triangles.push_back({b_first + t[0], b_first + t[1], b_first + t[2]});
          scratch.centres.push_back(centroid);
          scratch.radii.push_back(
              std::sqrt(std::max({(u - centroid).squaredNorm(), (v - centroid).squaredNorm(),
                                  (w - centroid).squaredNorm()})));
        }
      }
      if (!scratch.triangles.empty()) {
        Bins const bins(scratch.centres, margin, lo, hi);
        for (int i = a_begin; i < a_end; ++i) {
          Vector3d const &x = p.pos[i];
          if (!in_overlap(x))
            continue;
          scratch.found.clear();
          bins.near(x, [&](int t) {
            double const within = range + scratch.radii[t] + 2. * m_built_skin;
            if ((x - scratch.centres[t]).squaredNorm() < within * within &&
                distance_to_triangle(x, at_b(scratch.triangles[t][0]),
                                     at_b(scratch.triangles[t][1]),
                                     at_b(scratch.triangles[t][2])) < exact_within)
              scratch.found.push_back(t);
          });
          if (scratch.found.empty())
            continue;
          std::sort(scratch.found.begin(), scratch.found.end()); // B's triangle order
          int const begin = static_cast<int>(out.near_triangles.size());
          for (int t : scratch.found)
            out.near_triangles.push_back(scratch.triangles[t]);
          out.nodes.push_back({i, begin, static_cast<int>(out.near_triangles.size()), pair});
        }
      }

      // --- edges of A against the edges of B, each pair once (A < B) ---------
      if (cb < ca)
        continue;
      scratch.edges.clear();
      scratch.centres.clear();
      scratch.radii.clear();
      for (auto const &e : mesh_b.edges()) {
        Vector3d const u = at_b(b_first + e.b), v = at_b(b_first + e.c);
        Vector3d const mid = 0.5 * (u + v);
        if (in_overlap(mid)) {
          scratch.edges.push_back({b_first + e.b, b_first + e.c});
          scratch.centres.push_back(mid);
          scratch.radii.push_back(0.5 * (u - v).norm());
        }
      }
      if (scratch.edges.empty())
        continue;
      Bins const bins(scratch.centres, margin, lo, hi);
      int const a_first = cells[ca].first_particle;
      for (auto const &e : cells[ca].type->mesh().edges()) {
        Vector3d const &u = p.pos[a_first + e.b], &v = p.pos[a_first + e.c];
        Vector3d const mid = 0.5 * (u + v);
        if (!in_overlap(mid))
          continue;
        double const half = 0.5 * (u - v).norm();
        scratch.found.clear();
        bins.near(mid, [&](int f) {
          double const within = range + half + scratch.radii[f] + 2. * m_built_skin;
          if ((mid - scratch.centres[f]).squaredNorm() < within * within &&
              distance_between_segments(u, v, at_b(scratch.edges[f][0]),
                                        at_b(scratch.edges[f][1])) < exact_within)
            scratch.found.push_back(f);
        });
        std::sort(scratch.found.begin(), scratch.found.end()); // B's edge order
        for (int f : scratch.found)
          out.edges.push_back({{a_first + e.b, a_first + e.c}, scratch.edges[f], pair});
      }
    }
  };
  m_found.resize(cells.size());
  int const threads = omp_get_max_threads();
  m_scratch.resize(static_cast<std::size_t>(threads));
  // this rank's cells A: a contiguous share (all of them on one rank)
  auto const [a_begin, a_end] = search_share(n_cells);
  m_search_seconds.resize(cells.size());
  auto const timed_search = [&](int ca, Scratch &scratch) {
    auto const start = std::chrono::steady_clock::now();
    search(ca, m_found[ca], scratch);
    m_search_seconds[ca] =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  if (threads > 1) {
#pragma omp parallel for schedule(dynamic)
    for (int ca = a_begin; ca < a_end; ++ca)
      timed_search(ca, m_scratch[omp_get_thread_num()]);
  } else {
    for (int ca = a_begin; ca < a_end; ++ca)
      timed_search(ca, m_scratch[0]);
  }
  share_search(a_begin, a_end, [&](int ca, int cb) {
    return table[p.type[cells[ca].first_particle] * types + p.type[cells[cb].first_particle]];
  });
  for (int ca = 0; ca < n_cells; ++ca) {
    Found const &found = m_found[ca];
    int const offset = static_cast<int>(m_near_triangles.size());
    int const pairs = static_cast<int>(m_cell_pairs.size());
    m_cell_pairs.insert(m_cell_pairs.end(), found.pairs.begin(), found.pairs.end());
    for (NodeCandidates q : found.nodes) {
      q.begin += offset;
      q.end += offset;
      q.pair += pairs;
      m_node_candidates.push_back(q);
    }
    m_near_triangles.insert(m_near_triangles.end(), found.near_triangles.begin(),
                            found.near_triangles.end());
    for (EdgeCandidate e : found.edges) {
      e.pair += pairs;
      m_edge_candidates.push_back(e);
    }
  }
}

template <typename Eval>
void MembraneContacts::collect(int begin, int end, Eval const &eval) const {
  // contiguous parts of [begin, end), one per thread, each appending to its
  // own list; the lists are joined in order, so the contacts and their order
  // do not depend on the number of threads
  int const n = end - begin;
  int const parts = run_parallel(n) ? omp_get_max_threads() : 1;
  m_part_contacts.resize(static_cast<std::size_t>(parts));
  auto const part = [&](int t) {
    auto &out = m_part_contacts[t];
    out.clear();
    int const last = begin + static_cast<int>(static_cast<long long>(n) * (t + 1) / parts);
    for (int k = begin + static_cast<int>(static_cast<long long>(n) * t / parts); k < last; ++k)
      if (!eval(k, out, false))
        return k;
    return end;
  };
  int failed = end;
  if (parts > 1) {
#pragma omp parallel for schedule(static) reduction(min : failed) num_threads(parts)
    for (int t = 0; t < parts; ++t)
      failed = std::min(failed, part(t));
  } else {
    failed = part(0);
  }
  // The rank with the first crossing (the ranks' shares are in order) reports
  // it: evaluated again, outside the parallel region, it throws the error,
  // whose message every rank raises.
  auto const &comm = *m_comm;
  int const reporter = comm.min(failed < end ? comm.rank() : comm.size());
  if (reporter < comm.size()) {
    std::string message =
        "membrane contact: a crossing (reported by rank " + std::to_string(reporter) + ")";
    if (comm.rank() == reporter) {
      try {
        eval(failed, m_contacts, true);
      } catch (std::exception const &e) { // any error: the others wait for its message
        message = e.what();
        if (comm.size() > 1)
          message += " [found by rank " + std::to_string(comm.rank()) + " of " +
                     std::to_string(comm.size()) + "]";
      }
    }
    throw SimulationError(comm.broadcast(message, reporter));
  }
  for (auto const &out : m_part_contacts)
    m_contacts.insert(m_contacts.end(), out.begin(), out.end());
}

void MembraneContacts::join_ranks(std::size_t from) const {
  auto const &comm = *m_comm;
  if (comm.size() == 1)
    return;
  // 13 doubles a contact (the node ids and the pair index are exact in a double)
  constexpr std::size_t fields = 13;
  std::vector<double> local;
  local.reserve((m_contacts.size() - from) * fields);
  for (std::size_t k = from; k < m_contacts.size(); ++k) {
    Contact const &c = m_contacts[k];
    for (int m = 0; m < 4; ++m)
      local.push_back(c.node[m]);
    local.insert(local.end(), c.w.begin(), c.w.end());
    local.insert(local.end(), {c.direction[0], c.direction[1], c.direction[2], c.d,
                               static_cast<double>(c.pair)});
  }
  std::vector<double> const all = comm.concatenate(local);
  m_contacts.resize(from);
  for (std::size_t k = 0; k < all.size(); k += fields) {
    double const *v = all.data() + k;
    Contact c;
    for (int m = 0; m < 4; ++m) {
      c.node[m] = static_cast<int>(v[m]);
      c.w[m] = v[4 + m];
    }
    c.direction = Vector3d(v[8], v[9], v[10]);
    c.d = v[11];
    c.pair = static_cast<int>(v[12]);
    c.ia = m_cell_pairs[c.pair].ia;
    m_contacts.push_back(c);
  }
}

std::vector<MembraneContacts::Contact> const &
MembraneContacts::contacts(Particles const &p, std::vector<oif::Cell> const &cells,
                           Vector3d const &box) const {
  if (!candidates_are_current(p, cells))
    find_candidates(p, cells, box);
  m_contacts.clear();
  if (m_node_candidates.empty() && m_edge_candidates.empty())
    return m_contacts; // (the same on every rank: no collective is skipped)
  // this rank's share of the candidates (or batches)
  auto const &comm = *m_comm;
  auto const share = [&](std::size_t n) { return comm.share(static_cast<int>(n)); };
  // each node against the nearest triangle of the other cell within range;
  // false (or with report, the error) if it has crossed
  auto const [node_begin, node_end] = share(m_node_candidates.size());
  collect(node_begin, node_end, [&](int k, std::vector<Contact> &out, bool report) {
    auto const &q = m_node_candidates[k];
    Vector3d const &x = p.pos[q.node];
    CellPair const &pair = m_cell_pairs[q.pair];
    SoftSphere const *ia = pair.ia;
    Vector3d const &shift = pair.shift;
    std::optional<Contact> best;
    bool inside = false; // on the inner side of the nearest triangle's interior
    for (int t = q.begin; t < q.end; ++t) {
      auto const &tri = m_near_triangles[t];
      Vector3d const a = p.pos[tri[0]] + shift, b = p.pos[tri[1]] + shift,
                     c = p.pos[tri[2]] + shift;
      bool interior = false;
      Vector3d const w = nearest_on_triangle(x, a, b, c, interior);
      Vector3d const pq = x - (w[0] * a + w[1] * b + w[2] * c);
      double const dist = pq.norm();
      if (dist >= ia->range() || (best && best->d + ia->offset <= dist))
        continue; // out of range, or a nearer triangle of B is known
      // outward normal (b - a) x (c - a)
      inside = interior && pq.dot((b - a).cross(c - a)) < 0.;
      best = Contact{{q.node, tri[0], tri[1], tri[2]},
                     {1., -w[0], -w[1], -w[2]},
                     pq / dist,
                     dist - ia->offset,
                     ia,
                     q.pair};
    }
    if (!best)
      return true;
    // only the nearest triangle decides: near a fold of B a node outside may
    // lie below the plane of another triangle
    if (inside || best->d <= 0.) {
      if (report && inside)
        crossed(p.id_of(q.node), p.cell[q.node], p.cell[cells[pair.other].first_particle],
                -(best->d + ia->offset), "has crossed the membrane");
      if (report)
        crossed(p.id_of(q.node), p.cell[q.node], p.cell[cells[pair.other].first_particle], best->d,
                "is within the offset of the membrane");
      return false;
    }
    out.push_back(*best);
    return true;
  });
  join_ranks(0);
  // each edge against the edges of the other cell whose nearest points lie
  // inside both, in batches: a vectorised pass finds the pairs that may be
  // in contact (most candidates are not), and only those are evaluated by
  // the exact test (nearest_on_segments), so the contacts are the same as
  // with the exact test alone
  int const n_edges = static_cast<int>(m_edge_candidates.size());
  std::size_t const node_contacts = m_contacts.size();
  auto const [batch_begin, batch_end] = share((n_edges + edge_batch - 1) / edge_batch);
  collect(batch_begin, batch_end, [&](int k, std::vector<Contact> &out, bool report) {
    int const first = k * edge_batch, m = std::min(edge_batch, n_edges - first);
    EdgeCandidate const *batch = m_edge_candidates.data() + first;
    alignas(64) double range2[edge_batch], shift[3][edge_batch];
    alignas(64) int ends[4][edge_batch]; // a1, b1 of A; a2, b2 of B (times 3)
    alignas(64) int maybe[edge_batch];
    for (int j = 0; j < m; ++j) {
      auto const &e = batch[j];
      CellPair const &pair = m_cell_pairs[e.pair];
      double const r = pair.ia->range() * (1. + 1e-4);
      range2[j] = r * r;
      for (int d = 0; d < 3; ++d)
        shift[d][j] = pair.shift[d];
      ends[0][j] = 3 * e.a[0], ends[1][j] = 3 * e.a[1];
      ends[2][j] = 3 * e.b[0], ends[3][j] = 3 * e.b[1];
    }
    double const *xs = p.pos.data()->data(); // a Vector3d is three contiguous doubles
#pragma omp simd
    for (int j = 0; j < m; ++j) {
      // nearest_on_segments() without its clamped branches: a pair counts only
      // when both parameters lie inside (0, 1) and the points within range.
      // Checked here with margins far above round-off (0.01 in s and t, 1e-4
      // of the range); nearly parallel edges (denom < 1e-6 a e, where s is
      // ill-conditioned) are left to the exact test. The ends are gathered
      // in this loop (a1, b1 of A; a2, b2 of B, shifted to A's image).
      int const i1 = ends[0][j], j1 = ends[1][j], i2 = ends[2][j], j2 = ends[3][j];
      double const sx = shift[0][j], sy = shift[1][j], sz = shift[2][j];
      double const a2x = xs[i2] + sx, a2y = xs[i2 + 1] + sy, a2z = xs[i2 + 2] + sz;
      double const d1x = xs[j1] - xs[i1], d1y = xs[j1 + 1] - xs[i1 + 1],
                   d1z = xs[j1 + 2] - xs[i1 + 2];
      double const d2x = (xs[j2] + sx) - a2x, d2y = (xs[j2 + 1] + sy) - a2y,
                   d2z = (xs[j2 + 2] + sz) - a2z;
      double const rx = xs[i1] - a2x, ry = xs[i1 + 1] - a2y, rz = xs[i1 + 2] - a2z;
      double const a = d1x * d1x + d1y * d1y + d1z * d1z, e = d2x * d2x + d2y * d2y + d2z * d2z;
      double const f = d2x * rx + d2y * ry + d2z * rz, c = d1x * rx + d1y * ry + d1z * rz;
      double const b = d1x * d2x + d1y * d2y + d1z * d2z;
      double const denom = a * e - b * b;
      bool const parallel = denom < 1e-6 * a * e;
      double const s = (b * f - c * e) / (parallel ? 1. : denom);
      double const t = (b * s + f) / e;
      double const px = rx + s * d1x - t * d2x, py = ry + s * d1y - t * d2y,
                   pz = rz + s * d1z - t * d2z;
      // (bitwise: no branch, so that the loop vectorises)
      maybe[j] = parallel | ((s > -0.01) & (s < 1.01) & (t > -0.01) & (t < 1.01) &
                             (px * px + py * py + pz * pz < range2[j]));
    }
    for (int j = 0; j < m; ++j) {
      if (!maybe[j])
        continue;
      auto const &e = batch[j];
      Vector3d const &a1 = p.pos[e.a[0]], &b1 = p.pos[e.a[1]];
      CellPair const &pair = m_cell_pairs[e.pair];
      Vector3d const a2 = p.pos[e.b[0]] + pair.shift, b2 = p.pos[e.b[1]] + pair.shift;
      auto const [s, t] = nearest_on_segments(a1, b1, a2, b2);
      if (!(s > 0. && s < 1. && t > 0. && t < 1.))
        continue; // an end is nearest: the node-triangle case
      Vector3d const diff = (a1 + s * (b1 - a1)) - (a2 + t * (b2 - a2));
      double const dist = diff.norm();
      if (dist >= pair.ia->range())
        continue;
      if (dist - pair.ia->offset <= 0.) {
        if (report)
          crossed(p.id_of(e.a[0]), p.cell[e.a[0]], p.cell[cells[pair.other].first_particle],
                  dist - pair.ia->offset, "has an edge through an edge");
        return false;
      }
      out.push_back({{e.a[0], e.a[1], e.b[0], e.b[1]},
                     {1. - s, s, -(1. - t), -t},
                     diff / dist,
                     dist - pair.ia->offset,
                     pair.ia,
                     e.pair});
    }
    return true;
  });
  join_ranks(node_contacts);
  return m_contacts;
}

void MembraneContacts::use(communication::Communicator const &comm,
                           std::vector<char> const *own_cells) const {
  // Candidates found for other ranks' shares (or for one rank's own store),
  // or for other own cells, are searched again, on every rank of @p comm at once.
  std::vector<char> const none;
  if (m_comm != &comm || (own_cells ? *own_cells : none) != m_own) {
    m_own = own_cells ? *own_cells : none;
    m_valid = false;
    m_search_seconds.clear(); // (which split the search on every rank alike)
  }
  m_comm = &comm;
}

void MembraneContacts::add_forces(Particles &p, std::vector<oif::Cell> const &cells,
                                  Vector3d const &box, communication::Communicator const &comm,
                                  std::vector<char> const *own_cells) {
  use(comm, own_cells);
  // one pass in node order: the same sums on any number of threads
  for (auto const &k : contacts(p, cells, box)) {
    Vector3d const f = k.ia->force(k.d) * k.direction;
    for (int m = 0; m < 4; ++m)
      p.force[k.node[m]] += k.w[m] * f;
  }
}

double MembraneContacts::energy(Particles const &p, std::vector<oif::Cell> const &cells,
                                Vector3d const &box,
                                communication::Communicator const &comm) const {
  use(comm, nullptr);
  double energy = 0.;
  for (auto const &k : contacts(p, cells, box))
    energy += k.ia->energy(k.d);
  return energy;
}

} // namespace cellflow::nonbonded
