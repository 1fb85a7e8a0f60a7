/// @file STREAM-like triad a = b + s c, to measure the memory bandwidth that
/// the LB benchmark compares itself with (maintainer/benchmarks/lb.py).
#pragma once

#include <cstddef>

namespace cellflow::utils {

/// Best bandwidth (bytes/s) of @p repeats triads over arrays of @p n doubles,
/// counting 24 bytes per element (two loads, one store, no write-allocate, as STREAM).
double stream_triad_bandwidth(std::size_t n, int repeats);

/// Best bandwidth (bytes/s) of @p repeats in-place updates a = s a + t over an
/// array of @p n doubles, counting 16 bytes per element (one load, one store
/// to the same line): the access pattern of an in-place LB step, which moves
/// no write-allocate traffic. Its ceiling on these machines is lower than the
/// triad's real traffic (24 counted + 8 write-allocate bytes per element).
double stream_update_bandwidth(std::size_t n, int repeats);

} // namespace cellflow::utils
