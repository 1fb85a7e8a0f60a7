/// @file The OpenMP conventions of the core's particle loops.
///
/// Loops over particles, cells or touched lattice nodes are shared among the
/// OpenMP threads when they are long enough to pay for the fork. Every such
/// loop writes only to its own items (or sums per item in a fixed order), so
/// results do not depend on the number of threads. Exceptions must not leave
/// an OpenMP region: loops that can fail find the first failing item with
/// first_index() and report it afterwards.
#pragma once

#include <algorithm>

namespace cellflow {

/// Loops over fewer items than this run on one thread: the fork and join of
/// a parallel region cost a few microseconds, about the time of a whole loop
/// over one 400-node cell (measured with the shear-cell benchmark).
constexpr int parallel_items = 2048;

/// The smallest i in [0, n) for which @p pred(i) holds, or n if none does.
template <typename Pred> int first_index(int n, Pred pred) {
  int first = n;
#pragma omp parallel for schedule(static) reduction(min : first) if (n > parallel_items)
  for (int i = 0; i < n; ++i)
    if (pred(i))
      first = std::min(first, i);
  return first;
}

} // namespace cellflow
