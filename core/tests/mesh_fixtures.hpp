// Small meshes for the unit tests: a regular tetrahedron and geodesic spheres.
#pragma once

#include "oif/Mesh.hpp"

#include <cmath>
#include <map>
#include <utility>
#include <vector>

namespace cellflow::test {

struct MeshData {
  std::vector<Vector3d> nodes;
  std::vector<oif::Triangle> triangles;
};

/// Regular tetrahedron of edge length @p s centred at the origin, outward.
inline MeshData tetrahedron(double s) {
  double const c = s / std::sqrt(8.);
  return {{{c, c, c}, {c, -c, -c}, {-c, c, -c}, {-c, -c, c}},
          {{0, 1, 2}, {0, 3, 1}, {0, 2, 3}, {1, 3, 2}}};
}

/// Icosahedron subdivided @p levels times and projected on a sphere of
/// @p radius (12, 42, 162, ... nodes), outward.
inline MeshData icosphere(int levels, double radius) {
  double const t = (1. + std::sqrt(5.)) / 2.;
  MeshData m;
  m.nodes = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
             {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  m.triangles = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                 {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                 {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                 {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int level = 0; level < levels; ++level) {
    std::map<std::pair<int, int>, int> middle;
    auto mid = [&](int a, int b) {
      auto const key = std::minmax(a, b);
      auto it = middle.find(key);
      if (it != middle.end())
        return it->second;
      m.nodes.push_back(0.5 * (m.nodes[a] + m.nodes[b]));
      return middle[key] = static_cast<int>(m.nodes.size()) - 1;
    };
    std::vector<oif::Triangle> finer;
    for (auto const &tr : m.triangles) {
      int const ab = mid(tr[0], tr[1]), bc = mid(tr[1], tr[2]), ca = mid(tr[2], tr[0]);
      finer.push_back({tr[0], ab, ca});
      finer.push_back({tr[1], bc, ab});
      finer.push_back({tr[2], ca, bc});
      finer.push_back({ab, bc, ca});
    }
    m.triangles = std::move(finer);
  }
  for (auto &x : m.nodes)
    x = radius * x.normalized();
  return m;
}

} // namespace cellflow::test
