/// @file STREAM-like triad a = b + s c, to measure the memory bandwidth that
/// the LB benchmark compares itself with (maintainer/benchmarks/lb.py).
#pragma once

#include <cstddef>

namespace cellflow::utils {

/// Best bandwidth (bytes/s) of @p repeats triads over arrays of @p n doubles,
/// counting 24 bytes per element (two loads, one store, no write-allocate, as STREAM).
double stream_triad_bandwidth(std::size_t n, int repeats);

} // namespace cellflow::utils
