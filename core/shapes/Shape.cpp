#include "shapes/Shape.hpp"

#include "utils/errors.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace cellflow::shapes {

namespace {
void check_direction(char const *object, int direction) {
  require(direction == 1 || direction == -1, object, "direction", "+1 or -1", direction);
}
void check_finite(char const *object, char const *param, Vector3d const &v) {
  require(v.allFinite(), object, param, "finite", v.transpose());
}
} // namespace

double Shape::distance_and_normal(Vector3d const &pos, Vector3d &normal) const {
  // a step relative to the coordinates, so that any unit system works
  double const dist = distance(pos);
  double const scale = std::max(pos.cwiseAbs().maxCoeff(), std::abs(dist));
  double const h = 1e-7 * (scale > 0. ? scale : 1.);
  Vector3d g;
  for (int d = 0; d < 3; ++d) {
    Vector3d dx = Vector3d::Zero();
    dx[d] = h;
    g[d] = distance(pos + dx) - distance(pos - dx);
  }
  double const norm = g.norm();
  normal = norm > 0. ? Vector3d(g / norm) : Vector3d::Zero();
  return dist;
}

Wall::Wall(Vector3d const &normal, double dist) : m_dist(dist) {
  check_finite("Wall", "normal", normal);
  require(normal.norm() > 0., "Wall", "normal", "a non-zero vector", normal.transpose());
  require(std::isfinite(dist), "Wall", "dist", "finite", dist);
  m_normal = normal.normalized();
}

double Wall::distance(Vector3d const &pos) const {
  return m_normal.dot(pos) - m_dist;
}

double Wall::distance_and_normal(Vector3d const &pos, Vector3d &normal) const {
  normal = m_normal;
  return distance(pos);
}

Sphere::Sphere(Vector3d const &center, double radius, int direction)
    : m_center(center), m_radius(radius), m_direction(direction) {
  check_finite("Sphere", "center", center);
  require(std::isfinite(radius) && radius > 0., "Sphere", "radius", "> 0", radius);
  check_direction("Sphere", direction);
}

double Sphere::distance(Vector3d const &pos) const {
  return m_direction * ((pos - m_center).norm() - m_radius);
}

double Sphere::distance_and_normal(Vector3d const &pos, Vector3d &normal) const {
  Vector3d const d = pos - m_center;
  double const r = d.norm();
  normal = r > 0. ? Vector3d(m_direction * d / r) : Vector3d::Zero();
  return m_direction * (r - m_radius);
}

Cylinder::Cylinder(Vector3d const &center, Vector3d const &axis, double radius, double length,
                   int direction)
    : m_center(center), m_radius(radius), m_half_length(0.5 * length), m_direction(direction) {
  check_finite("Cylinder", "center", center);
  check_finite("Cylinder", "axis", axis);
  require(axis.norm() > 0., "Cylinder", "axis", "a non-zero vector", axis.transpose());
  require(std::isfinite(radius) && radius > 0., "Cylinder", "radius", "> 0", radius);
  require(length > 0., "Cylinder", "length", "> 0 (inf for an infinite cylinder)", length);
  check_direction("Cylinder", direction);
  m_axis = axis.normalized();
}

double Cylinder::distance(Vector3d const &pos) const {
  Vector3d normal;
  return distance_and_normal(pos, normal);
}

double Cylinder::distance_and_normal(Vector3d const &pos, Vector3d &normal) const {
  Vector3d const d = pos - m_center;
  double const z = m_axis.dot(d);
  Vector3d const radial_vector = d - z * m_axis;
  double const r = radial_vector.norm();
  Vector3d const radial = r > 0. ? Vector3d(radial_vector / r) : Vector3d::Zero();
  Vector3d const axial = (z < 0. ? -1. : 1.) * m_axis;
  double const dr = r - m_radius;
  double const dz = std::abs(z) - m_half_length;
  double dist;
  if (dr <= 0. && dz <= 0.) { // inside: the nearer of the mantle and the caps
    dist = std::max(dr, dz);
    normal = dr > dz ? radial : axial;
  } else {
    double const pr = std::max(dr, 0.), pz = std::max(dz, 0.);
    dist = std::sqrt(pr * pr + pz * pz);
    normal = (pr * radial + pz * axial) / dist;
  }
  normal *= m_direction;
  return m_direction * dist;
}

Rhomboid::Rhomboid(Vector3d const &corner, Vector3d const &a, Vector3d const &b, Vector3d const &c,
                   int direction)
    : m_corner(corner), m_edges{a, b, c}, m_direction(direction) {
  check_finite("Rhomboid", "corner", corner);
  check_finite("Rhomboid", "a", a);
  check_finite("Rhomboid", "b", b);
  check_finite("Rhomboid", "c", c);
  check_direction("Rhomboid", direction);
  double const volume = a.dot(b.cross(c));
  require(std::abs(volume) > 1e-12 * a.norm() * b.norm() * c.norm() && a.norm() > 0. &&
              b.norm() > 0. && c.norm() > 0.,
          "Rhomboid", "a, b, c", "three linearly independent edge vectors", volume);
  for (int k = 0; k < 3; ++k) {
    Vector3d const &e1 = m_edges[(k + 1) % 3];
    Vector3d const &e2 = m_edges[(k + 2) % 3];
    Vector3d n = e1.cross(e2).normalized();
    // The face through the corner spanned by e1, e2; the opposite face is at
    // corner + edge_k. Orient n from the corner face outward (away from edge_k).
    if (n.dot(m_edges[k]) > 0.)
      n = -n;
    m_normals[k] = n;
    m_width[k] = -n.dot(m_edges[k]);
  }
  double const tol = 1e-12;
  m_orthogonal = std::abs(a.normalized().dot(b.normalized())) < tol &&
                 std::abs(a.normalized().dot(c.normalized())) < tol &&
                 std::abs(b.normalized().dot(c.normalized())) < tol;
}

double Rhomboid::distance(Vector3d const &pos) const {
  Vector3d const d = pos - m_corner;
  double plane_max = -std::numeric_limits<double>::infinity();
  double outside2 = 0.;
  for (int k = 0; k < 3; ++k) {
    // signed distances from the two faces with normal +-m_normals[k]
    double const s = m_normals[k].dot(d);             // > 0 outside the corner face
    double const face = std::max(s, -s - m_width[k]); // the nearer of the two faces
    plane_max = std::max(plane_max, face);
    if (face > 0.)
      outside2 += face * face;
  }
  double dist = plane_max;
  if (plane_max > 0. && m_orthogonal)
    dist = std::sqrt(outside2);
  return m_direction * dist;
}

Union::Union(std::vector<std::shared_ptr<Shape const>> shapes) : m_shapes(std::move(shapes)) {
  require(!m_shapes.empty(), "Union", "shapes", "a non-empty list of shapes", 0);
  for (auto const &s : m_shapes)
    if (!s)
      throw std::invalid_argument("Union: 'shapes' must not contain None");
}

double Union::distance(Vector3d const &pos) const {
  double dist = std::numeric_limits<double>::infinity();
  for (auto const &s : m_shapes)
    dist = std::min(dist, s->distance(pos));
  return dist;
}

double Union::distance_and_normal(Vector3d const &pos, Vector3d &normal) const {
  double dist = std::numeric_limits<double>::infinity();
  normal = Vector3d::Zero();
  for (auto const &s : m_shapes) {
    Vector3d n;
    double const d = s->distance_and_normal(pos, n);
    if (d < dist) {
      dist = d;
      normal = n;
    }
  }
  return dist;
}

Inverted::Inverted(std::shared_ptr<Shape const> shape) : m_shape(std::move(shape)) {
  if (!m_shape)
    throw std::invalid_argument("Inverted: 'shape' must be a shape (got None)");
}

} // namespace cellflow::shapes
