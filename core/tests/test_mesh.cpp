// Mesh validation and orientation.
#include "mesh_fixtures.hpp"
#include "oif/Mesh.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>

using namespace cellflow;
using namespace cellflow::oif;

namespace {
std::string first_problem(test::MeshData const &m) {
  auto const problems = check_mesh(m.nodes, m.triangles);
  return problems.empty() ? std::string() : problems.front().message;
}
bool contains(std::string const &s, char const *part) {
  return s.find(part) != std::string::npos;
}
} // namespace

TEST(Mesh, ValidMeshesHaveNoProblems) {
  EXPECT_EQ(first_problem(test::tetrahedron(1.)), "");
  auto const sphere = test::icosphere(2, 4.);
  EXPECT_EQ(sphere.nodes.size(), 162u);
  EXPECT_EQ(first_problem(sphere), "");
  Mesh const mesh(sphere.nodes, sphere.triangles);
  EXPECT_EQ(mesh.edges().size(), 480u); // E = 3F/2
}

TEST(Mesh, EdgesKnowTheirWings) {
  auto const m = test::icosphere(1, 1.);
  Mesh const mesh(m.nodes, m.triangles);
  // (a, b, c) and (c, b, d) must be triangles of the mesh in cyclic order
  auto has = [&](int i, int j, int k) {
    return std::any_of(m.triangles.begin(), m.triangles.end(), [&](Triangle const &t) {
      for (int r = 0; r < 3; ++r)
        if (t[r] == i && t[(r + 1) % 3] == j && t[(r + 2) % 3] == k)
          return true;
      return false;
    });
  };
  std::set<std::pair<int, int>> seen;
  for (auto const &e : mesh.edges()) {
    EXPECT_TRUE(has(e.a, e.b, e.c));
    EXPECT_TRUE(has(e.c, e.b, e.d));
    EXPECT_TRUE(seen.insert(std::minmax(e.b, e.c)).second);
  }
}

// Every share (item, role) is listed once, under its own node, in item order:
// the order of a loop that adds the items' forces one after the other.
TEST(Mesh, IncidenceListsEveryShareOnceInItemOrder) {
  auto const m = test::icosphere(2, 1.);
  Mesh const mesh(m.nodes, m.triangles);
  auto const check = [&](Incidence const &inc, auto const &node_of, int n_items, int roles) {
    ASSERT_EQ(inc.begin.size(), static_cast<std::size_t>(mesh.n_nodes()) + 1);
    ASSERT_EQ(inc.slot.size(), static_cast<std::size_t>(roles * n_items));
    std::vector<int> seen(inc.slot.size(), 0);
    for (int i = 0; i < mesh.n_nodes(); ++i) {
      int last = -1;
      for (int s = inc.begin[i]; s < inc.begin[i + 1]; ++s) {
        int const at = inc.slot[s];
        int const role = at / (3 * n_items), item = at % (3 * n_items);
        ASSERT_LT(role, roles);
        ASSERT_LT(item, n_items);
        EXPECT_EQ(node_of(item, role), i);
        EXPECT_GT(item * roles + role, last);
        last = item * roles + role;
        ++seen[item * roles + role];
      }
    }
    EXPECT_TRUE(std::all_of(seen.begin(), seen.end(), [](int n) { return n == 1; }));
  };
  auto const &edges = mesh.edges();
  check(
      mesh.edge_incidence(),
      [&](int k, int r) {
        Edge const &e = edges[k];
        return r == 0 ? e.a : r == 1 ? e.b : r == 2 ? e.c : e.d;
      },
      static_cast<int>(edges.size()), 4);
  check(
      mesh.triangle_incidence(), [&](int t, int r) { return m.triangles[t][r]; },
      static_cast<int>(m.triangles.size()), 3);
}

TEST(Mesh, EachDefectIsNamed) {
  auto m = test::icosphere(1, 1.);
  auto broken = m;
  broken.triangles.pop_back();
  EXPECT_TRUE(contains(first_problem(broken), "open"));

  broken = m;
  broken.triangles[3][1] = 99;
  EXPECT_TRUE(contains(first_problem(broken), "out of range"));
  EXPECT_EQ(check_mesh(broken.nodes, broken.triangles).front().triangle, 3);

  broken = m;
  broken.triangles[5][2] = broken.triangles[5][0];
  EXPECT_TRUE(contains(first_problem(broken), "repeats a node"));

  broken = m;
  broken.nodes[m.triangles[0][0]] = broken.nodes[m.triangles[0][1]];
  EXPECT_TRUE(contains(first_problem(broken), "duplicate node"));
  EXPECT_EQ(check_mesh(broken.nodes, broken.triangles).front().node,
            std::max(m.triangles[0][0], m.triangles[0][1]));

  // node a of triangle 0 onto the middle of the opposite edge: zero area
  Vector3d const b0 = m.nodes[m.triangles[0][1]], c0 = m.nodes[m.triangles[0][2]];
  broken = m;
  broken.nodes[m.triangles[0][0]] = 0.5 * (b0 + c0);
  EXPECT_TRUE(contains(first_problem(broken), "degenerate"));

  // ... and 0.005 edge lengths off it: angles of 0.57 degrees at b and c
  Vector3d const off = (b0 - c0).cross(m.nodes[m.triangles[0][0]] - c0).cross(b0 - c0).normalized();
  broken.nodes[m.triangles[0][0]] = 0.5 * (b0 + c0) + 0.005 * (b0 - c0).norm() * off;
  EXPECT_TRUE(contains(first_problem(broken), "a sliver"));

  broken = m;
  broken.triangles.push_back(broken.triangles[7]);
  EXPECT_TRUE(contains(first_problem(broken), "duplicates triangle 7"));

  broken = m;
  std::swap(broken.triangles[4][1], broken.triangles[4][2]);
  EXPECT_TRUE(contains(first_problem(broken), "inconsistent orientation"));

  broken = m;
  for (auto &t : broken.triangles)
    std::swap(t[1], t[2]);
  EXPECT_TRUE(contains(first_problem(broken), "inward"));

  broken = m;
  broken.nodes.emplace_back(5., 5., 5.);
  EXPECT_TRUE(contains(first_problem(broken), "belongs to no triangle"));

  broken = m;
  auto const tet = test::tetrahedron(0.5);
  int const offset = static_cast<int>(broken.nodes.size());
  for (auto const &x : tet.nodes)
    broken.nodes.push_back(x + Vector3d(5, 0, 0));
  for (auto t : tet.triangles)
    broken.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  EXPECT_TRUE(contains(first_problem(broken), "2 separate pieces"));

  // two tetrahedra sharing one node: closed, every edge in two triangles, but pinched
  auto pinched = test::tetrahedron(1.);
  auto const second = test::tetrahedron(1.);
  int const shift = 3; // node 0 of the second one is node 0 of the first
  Vector3d const apex = pinched.nodes[0];
  for (int i = 1; i < 4; ++i)
    pinched.nodes.push_back(2. * apex - second.nodes[i]); // point reflection: outward still
  for (auto t : second.triangles) {
    oif::Triangle u;
    for (int k = 0; k < 3; ++k)
      u[k] = t[k] == 0 ? 0 : t[k] + shift;
    std::swap(u[1], u[2]); // the reflection reverses orientation
    pinched.triangles.push_back(u);
  }
  EXPECT_TRUE(contains(first_problem(pinched), "pinched at node 0"));

  broken = m;
  broken.nodes[0][1] = std::nan("");
  EXPECT_TRUE(contains(first_problem(broken), "non-finite"));

  EXPECT_THROW(Mesh(broken.nodes, broken.triangles), std::invalid_argument);
}

TEST(Mesh, OrientOutwardRepairsFlippedAndInwardTriangles) {
  auto const m = test::icosphere(1, 1.);
  auto flipped = m.triangles;
  std::swap(flipped[4][1], flipped[4][2]);
  std::swap(flipped[11][0], flipped[11][1]);
  EXPECT_EQ(orient_outward(m.nodes, flipped), 2);
  EXPECT_TRUE(check_mesh(m.nodes, flipped).empty());

  auto inward = m.triangles;
  for (auto &t : inward)
    std::swap(t[1], t[2]);
  EXPECT_EQ(orient_outward(m.nodes, inward), static_cast<int>(inward.size()));
  EXPECT_TRUE(check_mesh(m.nodes, inward).empty());
  EXPECT_GT(signed_volume(m.nodes, inward), 0.);

  auto open = m.triangles;
  open.pop_back();
  EXPECT_THROW(orient_outward(m.nodes, open), std::invalid_argument);
}
