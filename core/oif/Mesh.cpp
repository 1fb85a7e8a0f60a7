#include "oif/Mesh.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <queue>
#include <sstream>
#include <stdexcept>
#include <tuple>

namespace cellflow::oif {

namespace {

/// Directed edge from -> to of triangle tri; `third` is the remaining node.
struct HalfEdge {
  int from, to, third, tri;
  std::pair<int, int> key() const { return std::minmax(from, to); }
};

std::vector<HalfEdge> half_edges(std::vector<Triangle> const &triangles) {
  std::vector<HalfEdge> result;
  result.reserve(3 * triangles.size());
  for (int t = 0; t < static_cast<int>(triangles.size()); ++t) {
    auto const &tr = triangles[t];
    for (int k = 0; k < 3; ++k)
      result.push_back({tr[k], tr[(k + 1) % 3], tr[(k + 2) % 3], t});
  }
  std::sort(result.begin(), result.end(), [](HalfEdge const &l, HalfEdge const &r) {
    return std::make_tuple(l.key(), l.tri) < std::make_tuple(r.key(), r.tri);
  });
  return result;
}

/// Calls f(first, count) for every run of half-edges on the same undirected edge.
template <typename F> void for_each_edge(std::vector<HalfEdge> const &he, F f) {
  std::size_t i = 0;
  while (i < he.size()) {
    std::size_t j = i + 1;
    while (j < he.size() && he[j].key() == he[i].key())
      ++j;
    f(i, j - i);
    i = j;
  }
}

std::string tri_str(Triangle const &t) {
  std::ostringstream s;
  s << "(" << t[0] << ", " << t[1] << ", " << t[2] << ")";
  return s.str();
}

int find_root(std::vector<int> &parent, int i) {
  while (parent[i] != i)
    i = parent[i] = parent[parent[i]];
  return i;
}

/// Problems other than orientation; the orientation ones go to @p orientation.
std::vector<MeshProblem> check(std::vector<Vector3d> const &nodes,
                               std::vector<Triangle> const &triangles,
                               std::vector<MeshProblem> *orientation) {
  std::vector<MeshProblem> problems;
  int const n = static_cast<int>(nodes.size());
  int const m = static_cast<int>(triangles.size());
  if (n < 4 || m < 4) {
    problems.push_back({"a closed surface needs at least 4 nodes and 4 triangles (got " +
                        std::to_string(n) + " nodes, " + std::to_string(m) + " triangles)"});
    return problems;
  }
  for (int i = 0; i < n; ++i)
    if (!nodes[i].allFinite())
      problems.push_back({"node " + std::to_string(i) + " has a non-finite coordinate", -1, i});
  bool indices_ok = true;
  for (int t = 0; t < m; ++t) {
    auto const &tr = triangles[t];
    for (int k = 0; k < 3; ++k)
      if (tr[k] < 0 || tr[k] >= n) {
        problems.push_back({"triangle " + std::to_string(t) + " " + tri_str(tr) +
                                ": node index out of range 0.." + std::to_string(n - 1),
                            t});
        indices_ok = false;
        break;
      }
  }
  if (!indices_ok || !problems.empty())
    return problems;

  Vector3d lo = nodes[0], hi = nodes[0];
  for (auto const &x : nodes) {
    lo = lo.cwiseMin(x);
    hi = hi.cwiseMax(x);
  }
  double const tiny_area = 1e-12 * (hi - lo).squaredNorm();
  // Two nodes at one position (within 1e-9 of the mesh size): after a sort
  // by x, only nodes whose x differ by less than that need a comparison.
  double const tiny_length = 1e-9 * (hi - lo).norm();
  std::vector<int> by_x(n);
  std::iota(by_x.begin(), by_x.end(), 0);
  std::sort(by_x.begin(), by_x.end(), [&](int a, int b) { return nodes[a][0] < nodes[b][0]; });
  std::vector<char> reported(n, 0); // each duplicate once, against one original
  for (int k = 0; k < n; ++k)
    for (int l = k + 1; l < n && nodes[by_x[l]][0] - nodes[by_x[k]][0] <= tiny_length; ++l) {
      int const i = std::min(by_x[k], by_x[l]), j = std::max(by_x[k], by_x[l]);
      if (!reported[j] && !reported[i] && (nodes[j] - nodes[i]).norm() <= tiny_length) {
        reported[j] = 1;
        problems.push_back({"node " + std::to_string(j) + " is at the position of node " +
                                std::to_string(i) + " (duplicate node)",
                            -1, j});
      }
    }
  if (!problems.empty())
    return problems;
  // Angles below 1 degree make the area and bending forces ill-conditioned.
  double const min_angle = 1.0 * M_PI / 180.0;
  for (int t = 0; t < m; ++t) {
    auto const &tr = triangles[t];
    if (tr[0] == tr[1] || tr[1] == tr[2] || tr[0] == tr[2]) {
      problems.push_back(
          {"triangle " + std::to_string(t) + " " + tri_str(tr) + " repeats a node", t});
      continue;
    }
    double const area =
        0.5 * (nodes[tr[1]] - nodes[tr[0]]).cross(nodes[tr[2]] - nodes[tr[0]]).norm();
    if (!(area > tiny_area)) {
      problems.push_back(
          {"triangle " + std::to_string(t) + " " + tri_str(tr) + " is degenerate (zero area)", t});
      continue;
    }
    for (int k = 0; k < 3; ++k) {
      Vector3d const u = nodes[tr[(k + 1) % 3]] - nodes[tr[k]];
      Vector3d const v = nodes[tr[(k + 2) % 3]] - nodes[tr[k]];
      double const angle = std::atan2(u.cross(v).norm(), u.dot(v));
      if (angle < min_angle) {
        problems.push_back({"triangle " + std::to_string(t) + " " + tri_str(tr) +
                                " has an angle of " + std::to_string(angle * 180.0 / M_PI) +
                                " degrees at node " + std::to_string(tr[k]) +
                                " (below 1 degree: a sliver)",
                            t});
        break;
      }
    }
  }
  if (!problems.empty())
    return problems;

  std::vector<std::pair<Triangle, int>> sorted;
  for (int t = 0; t < m; ++t) {
    Triangle s = triangles[t];
    std::sort(s.begin(), s.end());
    sorted.emplace_back(s, t);
  }
  std::sort(sorted.begin(), sorted.end());
  for (int i = 1; i < m; ++i)
    if (sorted[i].first == sorted[i - 1].first)
      problems.push_back({"triangle " + std::to_string(sorted[i].second) + " " +
                              tri_str(triangles[sorted[i].second]) + " duplicates triangle " +
                              std::to_string(sorted[i - 1].second),
                          sorted[i].second});

  // Union-find over triangle corners (3 t + k): corners of the same node in two
  // triangles that share an edge are joined. One connected piece is one root
  // over all corners; a node whose corners have several roots is "pinched"
  // (two fans touching at a point, not a manifold).
  std::vector<int> corner_parent(3 * m);
  std::iota(corner_parent.begin(), corner_parent.end(), 0);
  auto corner = [&](int t, int node) {
    auto const &tr = triangles[t];
    return 3 * t + (tr[0] == node ? 0 : (tr[1] == node ? 1 : 2));
  };
  auto join = [&](int a, int b) {
    corner_parent[find_root(corner_parent, a)] = find_root(corner_parent, b);
  };
  for (int t = 0; t < m; ++t) // corners of one triangle belong to the same piece
    for (int k = 1; k < 3; ++k)
      join(3 * t, 3 * t + k);
  auto const he = half_edges(triangles);
  for_each_edge(he, [&](std::size_t first, std::size_t count) {
    auto const &e = he[first];
    std::string const edge =
        "edge (" + std::to_string(e.key().first) + ", " + std::to_string(e.key().second) + ")";
    if (count == 1)
      problems.push_back({"the surface is open: " + edge + " belongs to triangle " +
                              std::to_string(e.tri) + " only",
                          e.tri});
    else if (count > 2)
      problems.push_back({"the surface is not manifold: " + edge + " belongs to " +
                              std::to_string(count) + " triangles",
                          e.tri});
    else if (he[first + 1].from == e.from && orientation)
      orientation->push_back({"inconsistent orientation: triangles " + std::to_string(e.tri) +
                                  " and " + std::to_string(he[first + 1].tri) + " both run " +
                                  edge + " in the same direction",
                              he[first + 1].tri, -1, true});
  });
  // pieces: connect whole triangles across shared edges
  for_each_edge(he, [&](std::size_t first, std::size_t count) {
    for (std::size_t k = 1; k < count; ++k)
      join(3 * he[first].tri, 3 * he[first + k].tri);
  });
  std::vector<int> roots;
  for (int c = 0; c < 3 * m; ++c)
    roots.push_back(find_root(corner_parent, c));
  std::sort(roots.begin(), roots.end());
  auto const pieces = std::unique(roots.begin(), roots.end()) - roots.begin();
  // fans: a separate union-find that only joins corners of the same node
  std::iota(corner_parent.begin(), corner_parent.end(), 0);
  for_each_edge(he, [&](std::size_t first, std::size_t count) {
    if (count != 2)
      return;
    int const t1 = he[first].tri, t2 = he[first + 1].tri;
    for (int node : {he[first].from, he[first].to})
      join(corner(t1, node), corner(t2, node));
  });
  std::vector<int> fan_root(n, -1);
  std::vector<char> used(n, 0), pinched(n, 0);
  for (int t = 0; t < m; ++t)
    for (int k = 0; k < 3; ++k) {
      int const node = triangles[t][k];
      int const root = find_root(corner_parent, 3 * t + k);
      used[node] = 1;
      if (fan_root[node] < 0)
        fan_root[node] = root;
      else if (fan_root[node] != root)
        pinched[node] = 1;
    }
  for (int i = 0; i < n; ++i) {
    if (!used[i])
      problems.push_back({"node " + std::to_string(i) + " belongs to no triangle", -1, i});
    else if (pinched[i])
      problems.push_back({"the surface is pinched at node " + std::to_string(i) +
                              " (two fans of triangles touch there; not a manifold)",
                          -1, i});
  }
  if (pieces > 1)
    problems.push_back({"the mesh has " + std::to_string(pieces) +
                        " separate pieces; one cell must be one connected surface"});
  if (problems.empty() && orientation && orientation->empty() &&
      !(signed_volume(nodes, triangles) > 0.))
    orientation->push_back(
        {"the triangles are oriented inward (negative signed volume)", -1, -1, true});
  return problems;
}

} // namespace

double signed_volume(std::vector<Vector3d> const &nodes, std::vector<Triangle> const &triangles) {
  double v = 0.;
  for (auto const &t : triangles)
    v += nodes[t[0]].dot(nodes[t[1]].cross(nodes[t[2]]));
  return v / 6.;
}

std::vector<MeshProblem> check_mesh(std::vector<Vector3d> const &nodes,
                                    std::vector<Triangle> const &triangles) {
  std::vector<MeshProblem> orientation;
  auto problems = check(nodes, triangles, &orientation);
  problems.insert(problems.end(), orientation.begin(), orientation.end());
  return problems;
}

int orient_outward(std::vector<Vector3d> const &nodes, std::vector<Triangle> &triangles) {
  auto const problems = check(nodes, triangles, nullptr);
  if (!problems.empty())
    throw std::invalid_argument("Mesh: " + problems.front().message);
  int const m = static_cast<int>(triangles.size());
  // Neighbour across each edge, then a breadth-first walk that makes every
  // neighbour run the shared edge opposite to the triangle it was reached from.
  std::vector<std::vector<int>> neighbours(m);
  auto const he = half_edges(triangles);
  for_each_edge(he, [&](std::size_t first, std::size_t) {
    neighbours[he[first].tri].push_back(he[first + 1].tri);
    neighbours[he[first + 1].tri].push_back(he[first].tri);
  });
  auto runs = [](Triangle const &t, int from, int to) {
    for (int k = 0; k < 3; ++k)
      if (t[k] == from && t[(k + 1) % 3] == to)
        return true;
    return false;
  };
  std::vector<char> done(m, 0);
  int flipped = 0;
  std::queue<int> queue;
  queue.push(0);
  done[0] = 1;
  while (!queue.empty()) {
    int const t = queue.front();
    queue.pop();
    for (int u : neighbours[t]) {
      // the shared edge, in the direction t runs it
      auto const &tt = triangles[t];
      for (int k = 0; k < 3; ++k) {
        int const from = tt[k], to = tt[(k + 1) % 3];
        auto const &tu = triangles[u];
        if (std::find(tu.begin(), tu.end(), from) == tu.end() ||
            std::find(tu.begin(), tu.end(), to) == tu.end())
          continue;
        bool const same = runs(tu, from, to);
        if (!done[u]) {
          if (same) {
            std::swap(triangles[u][1], triangles[u][2]);
            ++flipped;
          }
          done[u] = 1;
          queue.push(u);
        } else if (same) {
          throw std::invalid_argument("Mesh: the surface is not orientable (triangle " +
                                      std::to_string(u) + ")");
        }
      }
    }
  }
  if (signed_volume(nodes, triangles) < 0.) {
    for (auto &t : triangles)
      std::swap(t[1], t[2]);
    flipped = m - flipped;
  }
  return flipped;
}

namespace {
/// The Incidence of items with R nodes each (a counting sort by node).
template <std::size_t R>
Incidence incidence(std::vector<std::array<int, R>> const &items, int n_nodes) {
  int const n = static_cast<int>(items.size());
  Incidence inc;
  inc.begin.assign(static_cast<std::size_t>(n_nodes) + 1, 0);
  for (auto const &item : items)
    for (int node : item)
      ++inc.begin[node + 1];
  for (int i = 0; i < n_nodes; ++i)
    inc.begin[i + 1] += inc.begin[i];
  inc.slot.resize(R * items.size());
  std::vector<int> next(inc.begin.begin(), inc.begin.end() - 1);
  for (int k = 0; k < n; ++k)
    for (int r = 0; r < static_cast<int>(R); ++r)
      inc.slot[next[items[k][r]]++] = 3 * r * n + k;
  return inc;
}
} // namespace

Mesh::Mesh(std::vector<Vector3d> nodes, std::vector<Triangle> triangles)
    : m_nodes(std::move(nodes)), m_triangles(std::move(triangles)) {
  auto const problems = check_mesh(m_nodes, m_triangles);
  if (!problems.empty()) {
    std::string msg = "Mesh: " + problems.front().message;
    if (problems.size() > 1)
      msg += " (and " + std::to_string(problems.size() - 1) + " more problems)";
    throw std::invalid_argument(msg);
  }
  auto const he = half_edges(m_triangles);
  m_edges.reserve(he.size() / 2);
  for_each_edge(he, [&](std::size_t first, std::size_t) {
    // he[first] runs from -> to in its triangle (a, from, to): wings a and d
    auto const &l = he[first];
    auto const &r = he[first + 1];
    m_edges.push_back({l.third, l.from, l.to, r.third});
  });
  std::vector<std::array<int, 4>> edge_nodes;
  edge_nodes.reserve(m_edges.size());
  for (auto const &e : m_edges)
    edge_nodes.push_back({e.a, e.b, e.c, e.d});
  m_edge_incidence = incidence(edge_nodes, n_nodes());
  m_triangle_incidence = incidence(m_triangles, n_nodes());
}

} // namespace cellflow::oif
