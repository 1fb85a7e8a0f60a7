/// @file Elementary functions written out so that loops over them vectorise.
#pragma once

#include <cmath>

namespace cellflow {

constexpr double pi = 3.14159265358979323846;

/// atan2(y, x) for y >= 0, in [0, pi], from one division, a rational function
/// and selects, without a library call, so that a `#pragma omp simd` loop over
/// it vectorises. The rational approximation is Cephes' atan (S. L. Moshier):
/// t = y/|x| is reduced to |u| <= 0.66 (u = t, (t - 1)/(t + 1) above 0.66, or
/// -1/t above tan(3 pi/8)), atan(u) = u + u^3 P(u^2)/Q(u^2) with a peak
/// relative error of 2.6e-18 there. Within 2 ulp of std::atan2 (tested).
inline double atan2_upper(double y, double x) {
  constexpr double p0 = -8.750608600031904122785e-1, p1 = -1.615753718733365076637e1,
                   p2 = -7.500855792314704667340e1, p3 = -1.228866684490136173410e2,
                   p4 = -6.485021904942025371773e1;
  constexpr double q0 = 2.485846490142306297962e1, q1 = 1.650270098316988542046e2,
                   q2 = 4.328810604912902668951e2, q3 = 4.853903996359136964868e2,
                   q4 = 1.945506571482613964425e2;
  constexpr double tan_3pi_8 = 2.41421356237309504880;
  constexpr double more_bits = 6.123233995736765886130e-17; // pi/2 - double(pi/2)
  double const ax = std::abs(x);
  bool const big = y > tan_3pi_8 * ax, medium = y > 0.66 * ax;
  double const num = big ? -ax : (medium ? y - ax : y);
  double const den = big ? y : (medium ? y + ax : ax);
  double const base = big ? 0.5 * pi : (medium ? 0.25 * pi : 0.);
  double const extra = big ? more_bits : (medium ? 0.5 * more_bits : 0.);
  double const u = num / den, z = u * u;
  double const p = (((p0 * z + p1) * z + p2) * z + p3) * z + p4;
  double const q = ((((z + q0) * z + q1) * z + q2) * z + q3) * z + q4;
  double const angle = base + ((u * z * p / q + u) + extra);
  return x < 0. ? pi - angle : angle;
}

} // namespace cellflow
