// Signed distances of the shapes against hand-computed values.
#include "shapes/Shape.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>

using namespace cellflow;
using namespace cellflow::shapes;

TEST(Shapes, WallDistanceIsSignedPlaneDistance) {
  Wall const wall(Vector3d(0, 0, 2), 1.5); // normal normalised internally
  EXPECT_DOUBLE_EQ(wall.distance({3, 4, 2.0}), 0.5);
  EXPECT_DOUBLE_EQ(wall.distance({3, 4, 1.0}), -0.5);
  EXPECT_TRUE(wall.is_inside({0, 0, 1.0}));
  EXPECT_THROW(Wall(Vector3d::Zero(), 1.), std::invalid_argument);
}

TEST(Shapes, SphereAndInversion) {
  Sphere const s(Vector3d(1, 1, 1), 2., 1);
  EXPECT_DOUBLE_EQ(s.distance({1, 1, 4}), 1.);
  EXPECT_DOUBLE_EQ(s.distance({1, 1, 1}), -2.);
  Sphere const hollow(Vector3d(1, 1, 1), 2., -1);
  EXPECT_DOUBLE_EQ(hollow.distance({1, 1, 4}), -1.);
  EXPECT_THROW(Sphere(Vector3d::Zero(), -1., 1), std::invalid_argument);
  EXPECT_THROW(Sphere(Vector3d::Zero(), 1., 0), std::invalid_argument);
}

TEST(Shapes, CylinderTubeAndCaps) {
  double const inf = std::numeric_limits<double>::infinity();
  Cylinder const tube(Vector3d(5, 5, 0), Vector3d(0, 0, 1), 3., inf, -1);
  EXPECT_DOUBLE_EQ(tube.distance({5, 6, 100}), 2.); // fluid inside, 2 from the wall
  EXPECT_DOUBLE_EQ(tube.distance({5, 9, -7}), -1.); // solid outside
  Cylinder const post(Vector3d(0, 0, 0), Vector3d(1, 0, 0), 1., 4., 1);
  EXPECT_DOUBLE_EQ(post.distance({3, 0, 0}), 1.);            // beyond the cap
  EXPECT_DOUBLE_EQ(post.distance({3, 0, 2}), std::sqrt(2.)); // beyond the rim edge
  EXPECT_DOUBLE_EQ(post.distance({0, 0, 0.5}), -0.5);
}

TEST(Shapes, RhomboidBoxIsExactAndSkewedIsPlaneBound) {
  Rhomboid const box(Vector3d(0, 0, 0), Vector3d(2, 0, 0), Vector3d(0, 3, 0), Vector3d(0, 0, 4), 1);
  EXPECT_DOUBLE_EQ(box.distance({1, 1, 1}), -1.);
  EXPECT_DOUBLE_EQ(box.distance({3, 1, 1}), 1.);
  EXPECT_DOUBLE_EQ(box.distance({3, 4, 2}), std::sqrt(2.)); // edge region
  EXPECT_DOUBLE_EQ(box.distance({1, 1.5, 5}), 1.);
  Rhomboid const skew(Vector3d(0, 0, 0), Vector3d(1, 0, 0), Vector3d(1, 1, 0), Vector3d(0, 0, 1),
                      1);
  EXPECT_TRUE(skew.is_inside({1.0, 0.5, 0.5}));
  EXPECT_FALSE(skew.is_inside({0.2, 0.5, 0.5}));
  EXPECT_THROW(
      Rhomboid(Vector3d::Zero(), Vector3d(1, 0, 0), Vector3d(2, 0, 0), Vector3d(0, 0, 1), 1),
      std::invalid_argument);
}

TEST(Shapes, UnionIsMinimumAndInvertedIsNegation) {
  auto a = std::make_shared<Sphere>(Vector3d(0, 0, 0), 1., 1);
  auto b = std::make_shared<Sphere>(Vector3d(4, 0, 0), 1., 1);
  Union const u({a, b});
  EXPECT_DOUBLE_EQ(u.distance({2, 0, 0}), 1.);
  EXPECT_DOUBLE_EQ(u.distance({4.5, 0, 0}), -0.5);
  Inverted const inv(a);
  EXPECT_DOUBLE_EQ(inv.distance({3, 0, 0}), -2.);
}

TEST(Shapes, NormalsAreTheGradientOfTheDistance) {
  // The analytic normals of the wall repulsion against central differences of
  // distance(): equal to the differencing error, O(h^2) = 1e-10 for h = 1e-5
  // on surfaces with curvature radius >= 1 (away from edges, where the
  // gradient jumps), and the same distance as distance().
  auto sphere = std::make_shared<Sphere>(Vector3d(1, 2, 3), 2., 1);
  auto tube = std::make_shared<Cylinder>(Vector3d(0, 0, 0), Vector3d(1, 1, 0), 3., 10., -1);
  auto post = std::make_shared<Cylinder>(Vector3d(5, 0, 0), Vector3d(0, 0, 1), 1., 4., 1);
  std::vector<std::shared_ptr<Shape const>> shapes{
      std::make_shared<Wall>(Vector3d(1, 2, -1), 0.5),
      sphere,
      std::make_shared<Sphere>(Vector3d(0, 0, 0), 5., -1),
      tube,
      post,
      std::make_shared<Union>(std::vector<std::shared_ptr<Shape const>>{sphere, post}),
      std::make_shared<Inverted>(sphere)};
  std::vector<Vector3d> const points{{0.3, -0.7, 1.9}, {2.2, 2.9, 4.4},  {5.4, 0.3, 0.1},
                                     {5.2, -0.1, 3.1}, {-1.5, 1.1, 0.4}, {6.9, 0.5, -0.8}};
  double const h = 1e-5;
  for (std::size_t k = 0; k < shapes.size(); ++k)
    for (auto const &x : points) {
      Vector3d numeric;
      for (int d = 0; d < 3; ++d) {
        Vector3d dx = Vector3d::Zero();
        dx[d] = h;
        numeric[d] = (shapes[k]->distance(x + dx) - shapes[k]->distance(x - dx)) / (2 * h);
      }
      Vector3d normal;
      double const dist = shapes[k]->distance_and_normal(x, normal);
      EXPECT_DOUBLE_EQ(dist, shapes[k]->distance(x)) << "shape " << k;
      EXPECT_NEAR(normal.norm(), 1., 1e-12) << "shape " << k;
      EXPECT_LT((normal - numeric).norm(), 1e-8) << "shape " << k << " at " << x.transpose();
    }
}
