/// @file D3Q19 velocity set in the ordering of ESPResSo 4.x (Dünweg, Schiller & Ladd 2007).
#pragma once

#include <array>

namespace cellflow::lb::d3q19 {

constexpr int Q = 19;

/// Lattice velocities c_i (lattice units). Pairs (1,2), (3,4), ... are opposite.
constexpr std::array<std::array<int, 3>, Q> c = {{{{0, 0, 0}},
                                                  {{1, 0, 0}},
                                                  {{-1, 0, 0}},
                                                  {{0, 1, 0}},
                                                  {{0, -1, 0}},
                                                  {{0, 0, 1}},
                                                  {{0, 0, -1}},
                                                  {{1, 1, 0}},
                                                  {{-1, -1, 0}},
                                                  {{1, -1, 0}},
                                                  {{-1, 1, 0}},
                                                  {{1, 0, 1}},
                                                  {{-1, 0, -1}},
                                                  {{1, 0, -1}},
                                                  {{-1, 0, 1}},
                                                  {{0, 1, 1}},
                                                  {{0, -1, -1}},
                                                  {{0, 1, -1}},
                                                  {{0, -1, 1}}}};

/// Lattice weights w_i; sum to one, second moment c_s^2 = 1/3.
constexpr std::array<double, Q> w = {1. / 3.,  1. / 18., 1. / 18., 1. / 18., 1. / 18.,
                                     1. / 18., 1. / 18., 1. / 36., 1. / 36., 1. / 36.,
                                     1. / 36., 1. / 36., 1. / 36., 1. / 36., 1. / 36.,
                                     1. / 36., 1. / 36., 1. / 36., 1. / 36.};

/// Index of the opposite velocity: c[opposite[i]] == -c[i].
constexpr std::array<int, Q> opposite = {0, 2,  1,  4,  3,  6,  5,  8,  7, 10,
                                         9, 12, 11, 14, 13, 16, 15, 18, 17};

constexpr double cs2 = 1. / 3.;

} // namespace cellflow::lb::d3q19
