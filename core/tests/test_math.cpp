// The vectorisable elementary functions against the C library, and the
// vectorised particle checks.
#include "utils/math.hpp"
#include "utils/parallel.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <random>
#include <vector>

using namespace cellflow;

TEST(Math, Atan2UpperMatchesTheLibraryWithinTwoUlp) {
  // Cephes' approximation is accurate to 2.6e-18 on its reduced interval; the
  // reduction and the final additions round a few times: 2 ulp is its
  // documented bound, and far below anything the bending force resolves.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(0., pi), log_r(-20., 20.);
  double worst = 0.;
  for (int k = 0; k < 200000; ++k) {
    double const phi = angle(rng), r = std::exp(log_r(rng));
    double const y = r * std::sin(phi), x = r * std::cos(phi);
    double const expected = std::atan2(y, x);
    double const ulp = std::abs(expected - std::nextafter(expected, INFINITY));
    worst = std::max(worst, std::abs(atan2_upper(y, x) - expected) / ulp);
  }
  EXPECT_LE(worst, 2.);
  // the edges of the reduction and the axes
  for (double t : {0., 0.66, 2.41421356237309504880, 1., 1e-300, 1e300}) {
    EXPECT_NEAR(atan2_upper(t, 1.), std::atan2(t, 1.), 4e-16 * std::max(1., t)) << t;
    EXPECT_NEAR(atan2_upper(t, -1.), std::atan2(t, -1.), 8e-16) << t;
  }
  EXPECT_DOUBLE_EQ(atan2_upper(1., 0.), 0.5 * pi);
  EXPECT_DOUBLE_EQ(atan2_upper(0., -2.), pi);
}

// The force and position checks of every step: the first vector with a
// component outside [-bound, bound], NaN and infinities included, on one
// thread and on several (the vectorised pass, then the search).
TEST(Math, FirstNotWithinFindsTheFirstBadVector) {
  for (int n : {2, 5, 5000}) { // (the first and last vector differ)
    std::vector<Vector3d> v(static_cast<std::size_t>(n), Vector3d(1., -2., 3.));
    EXPECT_EQ(first_not_within(v, 3.), n);
    EXPECT_EQ(first_not_within(v, 2.5), 0); // 3 is outside
    EXPECT_EQ(first_not_within(v, DBL_MAX), n);
    v.back() = Vector3d(1., std::nan(""), 3.);
    EXPECT_EQ(first_not_within(v, DBL_MAX), n - 1);
    v.front() = Vector3d(-INFINITY, 0., 0.);
    EXPECT_EQ(first_not_within(v, DBL_MAX), 0);
    v.front() = Vector3d(-DBL_MAX, 0., 0.); // finite
    EXPECT_EQ(first_not_within(v, DBL_MAX), n - 1);
  }
  EXPECT_EQ(first_not_within({}, 1.), 0);
}
