/// @file What a membrane force term sees of one cell: its mesh, the reference
/// geometry of its cell type and the particle arrays of its nodes.
#pragma once

#include "oif/Mesh.hpp"
#include "utils/Vector.hpp"
#include "utils/math.hpp"

#include <cmath>
#include <vector>

namespace cellflow::bonded {

/// Reference (relaxed) geometry of a mesh, shared by all cells of a type.
struct MeshReference {
  std::vector<double> edge_length;   ///< L0 per edge
  std::vector<double> edge_angle;    ///< phi0 per edge, see dihedral_angle()
  std::vector<double> triangle_area; ///< A0 per triangle
  double surface = 0.;               ///< S0
  double volume = 0.;                ///< V0
};

/// The nodes of one cell: node k of the mesh is pos[k], vel[k], force[k].
struct CellView {
  oif::Mesh const &mesh;
  MeshReference const &reference;
  Vector3d const *pos;
  Vector3d const *vel;
  Vector3d *force;
};

inline double triangle_area(Vector3d const &a, Vector3d const &b, Vector3d const &c) {
  return 0.5 * (b - a).cross(c - a).norm();
}

/// ESPResSo's object-in-fluid bending angle from the normals n1 = (a-b) x (c-b)
/// and n2 = (c-b) x (d-b) of the triangles (a, b, c) and (b, c, d) sharing the
/// edge b-c, in [0, 2 pi): pi for a flat membrane. phi = pi - angle(n1, n2),
/// and phi -> 2 pi - phi when n1.(d-a) < 0. The angle between the normals is
/// atan2(|n1 x n2|, n1.n2), accurate also near 0 and pi, where acos of the
/// cosine loses half the digits; the force loop computes it the same way.
inline double dihedral_angle(Vector3d const &n1, Vector3d const &n2, Vector3d const &d_minus_a) {
  double const phi = pi - atan2_upper(n1.cross(n2).norm(), n1.dot(n2));
  return n1.dot(d_minus_a) < 0. ? 2. * pi - phi : phi;
}

/// The bending angle of the edge b-c with wings a and d (see above).
inline double dihedral_angle(Vector3d const &a, Vector3d const &b, Vector3d const &c,
                             Vector3d const &d) {
  return dihedral_angle((a - b).cross(c - b), (c - b).cross(d - b), d - a);
}

/// Reference geometry of a mesh placed at @p pos (node k at pos[k]).
inline MeshReference reference_geometry(oif::Mesh const &mesh, Vector3d const *pos) {
  MeshReference ref;
  for (auto const &e : mesh.edges()) {
    ref.edge_length.push_back((pos[e.b] - pos[e.c]).norm());
    ref.edge_angle.push_back(dihedral_angle(pos[e.a], pos[e.b], pos[e.c], pos[e.d]));
  }
  for (auto const &t : mesh.triangles()) {
    ref.triangle_area.push_back(triangle_area(pos[t[0]], pos[t[1]], pos[t[2]]));
    ref.surface += ref.triangle_area.back();
    ref.volume += pos[t[0]].dot(pos[t[1]].cross(pos[t[2]])) / 6.;
  }
  return ref;
}

} // namespace cellflow::bonded
