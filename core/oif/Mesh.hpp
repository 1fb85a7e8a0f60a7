/// @file Closed triangulated membrane meshes: topology, validation, orientation.
///
/// Convention: every triangle (i, j, k) is oriented so that its right-hand
/// normal (x_j - x_i) x (x_k - x_i) points out of the cell; the signed volume
/// sum det[x_i, x_j, x_k]/6 is then positive. Each undirected edge B-C is
/// shared by two triangles, (A, B, C), which runs B -> C, and (C, B, D); A and
/// D are the edge's "wings" (ESPResSo's object-in-fluid local bond A, B, C, D).
#pragma once

#include "utils/Vector.hpp"

#include <array>
#include <string>
#include <vector>

namespace cellflow::oif {

using Triangle = std::array<int, 3>;

/// One edge with its two wings: triangles (a, b, c) and (c, b, d).
struct Edge {
  int a, b, c, d;
};

/// A defect found by check_mesh(). @c triangle and @c node are -1 when they do
/// not apply; the Python loader turns the triangle index into a file line.
struct MeshProblem {
  std::string message;
  int triangle = -1;
  int node = -1;
  bool orientation = false; ///< orient_outward() can repair it
};

/// Every defect of a surface mesh: too few nodes or triangles, indices out of
/// range, repeated indices, degenerate (zero-area) or duplicate triangles,
/// edges not shared by exactly two triangles (open or non-manifold), unused
/// nodes, several connected pieces, inconsistent or inward orientation.
/// An empty result means the mesh is a valid closed, outward-oriented surface.
std::vector<MeshProblem> check_mesh(std::vector<Vector3d> const &nodes,
                                    std::vector<Triangle> const &triangles);

/// Makes the orientation consistent and outward by flipping triangles.
/// @return the number of triangles flipped.
/// @throws std::invalid_argument if the mesh has a defect other than its
///         orientation, or cannot be oriented (a Moebius-like surface).
int orient_outward(std::vector<Vector3d> const &nodes, std::vector<Triangle> &triangles);

/// Signed volume enclosed by the triangles (positive for outward orientation).
double signed_volume(std::vector<Vector3d> const &nodes, std::vector<Triangle> const &triangles);

/// Where the force shares of each node lie in a per-item force array, for
/// items (edges, triangles) with R nodes each: the share of role r (0 .. R-1)
/// of item k has its x component at 3 r n + k, y at n later and z at 2 n
/// later (n items). Node i has its shares at slot[begin[i]] ..
/// slot[begin[i + 1] - 1], in item order (then role order). Summing a node's
/// shares in this order gives it the additions of a loop over the items, bit
/// for bit, without that loop's stores to and reloads of shared nodes.
struct Incidence {
  std::vector<int> begin; ///< n_nodes + 1 offsets into slot
  std::vector<int> slot;
};

/// A validated closed surface: reference node positions, triangles, edges.
class Mesh {
public:
  /// @throws std::invalid_argument naming the first defect found by check_mesh().
  Mesh(std::vector<Vector3d> nodes, std::vector<Triangle> triangles);

  int n_nodes() const { return static_cast<int>(m_nodes.size()); }
  std::vector<Vector3d> const &nodes() const { return m_nodes; }
  std::vector<Triangle> const &triangles() const { return m_triangles; }
  std::vector<Edge> const &edges() const { return m_edges; }
  /// The nodes' shares of the edge forces (roles a, b, c, d).
  Incidence const &edge_incidence() const { return m_edge_incidence; }
  /// The nodes' shares of the triangle forces (roles: the triangle's nodes 0, 1, 2).
  Incidence const &triangle_incidence() const { return m_triangle_incidence; }

private:
  std::vector<Vector3d> m_nodes;
  std::vector<Triangle> m_triangles;
  std::vector<Edge> m_edges;
  Incidence m_edge_incidence, m_triangle_incidence;
};

} // namespace cellflow::oif
