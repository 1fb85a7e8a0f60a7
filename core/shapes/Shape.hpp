/// @file Geometric shapes with a signed distance, used by LB boundaries and
/// (later) by wall repulsion of particles.
///
/// Convention (as in ESPResSo): distance() is positive outside the shape, where
/// fluid and particles live, and negative inside it. direction = -1 inverts a
/// shape (a Cylinder with direction -1 is a tube: everything outside the radius
/// is solid).
#pragma once

#include "utils/Vector.hpp"

#include <limits>
#include <memory>
#include <vector>

namespace cellflow::shapes {

class Shape {
public:
  virtual ~Shape() = default;
  /// Signed distance of @p pos from the surface (length units), > 0 outside.
  virtual double distance(Vector3d const &pos) const = 0;
  /// The signed distance and, in @p normal, its gradient: the unit normal of
  /// the nearest surface point, pointing away from the shape (zero where it is
  /// undefined, e.g. at a sphere's centre). The basic shapes give it exactly;
  /// the default takes central differences of distance() (six more calls).
  virtual double distance_and_normal(Vector3d const &pos, Vector3d &normal) const;
  bool is_inside(Vector3d const &pos) const { return distance(pos) <= 0.; }
};

/// Half-space n·x < dist (solid side), ESPResSo's Wall.
class Wall : public Shape {
public:
  Wall(Vector3d const &normal, double dist);
  double distance(Vector3d const &pos) const override;
  double distance_and_normal(Vector3d const &pos, Vector3d &normal) const override;
  Vector3d const &normal() const { return m_normal; }
  double dist() const { return m_dist; }

private:
  Vector3d m_normal;
  double m_dist;
};

class Sphere : public Shape {
public:
  Sphere(Vector3d const &center, double radius, int direction);
  double distance(Vector3d const &pos) const override;
  double distance_and_normal(Vector3d const &pos, Vector3d &normal) const override;

private:
  Vector3d m_center;
  double m_radius;
  int m_direction;
};

/// Finite (or infinite, length = inf) circular cylinder. direction = -1 gives a tube.
class Cylinder : public Shape {
public:
  Cylinder(Vector3d const &center, Vector3d const &axis, double radius, double length,
           int direction);
  double distance(Vector3d const &pos) const override;
  double distance_and_normal(Vector3d const &pos, Vector3d &normal) const override;

private:
  Vector3d m_center;
  Vector3d m_axis;
  double m_radius;
  double m_half_length;
  int m_direction;
};

/// Parallelepiped spanned by edges a, b, c from corner. Exact signed distance
/// for a box (orthogonal edges); for a skewed one the outside distance is the
/// largest face-plane distance, a lower bound near edges and corners.
class Rhomboid : public Shape {
public:
  Rhomboid(Vector3d const &corner, Vector3d const &a, Vector3d const &b, Vector3d const &c,
           int direction);
  double distance(Vector3d const &pos) const override;

private:
  Vector3d m_corner;
  Vector3d m_edges[3];
  Vector3d m_normals[3]; // unit normals of the faces through the corner, outward
  double m_width[3];     // extent of the rhomboid along each normal
  bool m_orthogonal;
  int m_direction;
};

/// Union of shapes: solid where any of them is.
class Union : public Shape {
public:
  explicit Union(std::vector<std::shared_ptr<Shape const>> shapes);
  double distance(Vector3d const &pos) const override;
  double distance_and_normal(Vector3d const &pos, Vector3d &normal) const override;

private:
  std::vector<std::shared_ptr<Shape const>> m_shapes;
};

/// The complement of a shape.
class Inverted : public Shape {
public:
  explicit Inverted(std::shared_ptr<Shape const> shape);
  double distance(Vector3d const &pos) const override { return -m_shape->distance(pos); }
  double distance_and_normal(Vector3d const &pos, Vector3d &normal) const override {
    double const d = -m_shape->distance_and_normal(pos, normal);
    normal = -normal;
    return d;
  }

private:
  std::shared_ptr<Shape const> m_shape;
};

} // namespace cellflow::shapes
