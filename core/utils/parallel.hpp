/// @file The OpenMP conventions of the core's particle loops.
///
/// Loops over particles, cells or touched lattice nodes are shared among the
/// OpenMP threads when they are long enough to pay for the fork. Every such
/// loop writes only to its own items (or sums per item in a fixed order), so
/// results do not depend on the number of threads. Exceptions must not leave
/// an OpenMP region: loops that can fail find the first failing item with
/// first_index() (first_not_within() for the range checks of vectors) and
/// report it afterwards.
#pragma once

#include "utils/Vector.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <type_traits>
#include <vector>

namespace cellflow {

/// Loops over fewer items than this run on one thread: the fork and join of
/// a parallel region cost a few microseconds, about the time of a whole loop
/// over one 400-node cell (measured with the shear-cell benchmark).
constexpr int parallel_items = 2048;

/// Whether a loop over @p n items is worth an OpenMP region. Short loops, and
/// every loop of a one-thread run, stay outside: even a region of one thread
/// costs about a microsecond.
inline bool run_parallel(long long n) {
  return n > parallel_items && omp_get_max_threads() > 1;
}

/// Calls f(i) for every i in [0, n), shared among the threads if run_parallel(n).
template <typename F> void parallel_for(int n, F &&f) {
  if (run_parallel(n)) {
#pragma omp parallel for schedule(static)
    for (int i = 0; i < n; ++i)
      f(i);
  } else {
    for (int i = 0; i < n; ++i)
      f(i);
  }
}

/// parallel_for() for a body that vectorises (`omp simd` on the loop).
/// The loops call a private copy of the body: f itself is shared with the
/// parallel region, which takes its address, after which GCC must assume
/// that the loop's stores (of a double, or of a char, which may alias
/// anything) change what f captured, reloads it in every iteration and keeps
/// the loop scalar.
template <typename F> void parallel_for_simd(int n, F &&f) {
  if (run_parallel(n)) {
#pragma omp parallel
    {
      std::decay_t<F> body = f;
#pragma omp for simd schedule(static)
      for (int i = 0; i < n; ++i)
        body(i);
    }
  } else {
    std::decay_t<F> body = f;
#pragma omp simd
    for (int i = 0; i < n; ++i)
      body(i);
  }
}

/// The smallest i in [0, n) for which @p pred(i) holds, or n if none does.
template <typename Pred> int first_index(int n, Pred &&pred) {
  int first = n;
  if (run_parallel(n)) {
#pragma omp parallel for schedule(static) reduction(min : first)
    for (int i = 0; i < n; ++i)
      if (pred(i))
        first = std::min(first, i);
  } else {
    for (int i = 0; i < n; ++i) // every pred(i) runs: it may do work on the side
      if (pred(i))
        first = std::min(first, i);
  }
  return first;
}

/// Whether @p pred(k) holds for any k in [0, n): one vectorised pass over all
/// of them (no early exit; shared among the threads if run_parallel(n)), for
/// tests that nearly always fail everywhere. The pass calls a private copy
/// of @p pred (see parallel_for_simd()).
template <typename Pred> bool any_simd(std::ptrdiff_t n, Pred &&pred) {
  int any = 0;
  if (run_parallel(n)) {
#pragma omp parallel reduction(| : any)
    {
      std::decay_t<Pred> test = pred;
#pragma omp for simd schedule(static)
      for (std::ptrdiff_t k = 0; k < n; ++k)
        any |= static_cast<int>(test(k));
    }
  } else {
    std::decay_t<Pred> test = pred;
#pragma omp simd reduction(| : any)
    for (std::ptrdiff_t k = 0; k < n; ++k)
      any |= static_cast<int>(test(k));
  }
  return any != 0;
}

/// The first of the vectors @p v with a component that is not within
/// [-bound, bound] (NaN never is; bound = DBL_MAX finds exactly the
/// non-finite ones), or v.size() if none. A vectorised test of all of them
/// first (nearly always, none fails), then the search.
inline int first_not_within(std::vector<Vector3d> const &v, double bound) {
  int const n = static_cast<int>(v.size());
  if (n == 0)
    return 0;
  double const *x = v.front().data(); // a Vector3d is three contiguous doubles
  std::ptrdiff_t const count = 3 * static_cast<std::ptrdiff_t>(n);
  if (!any_simd(count, [=](std::ptrdiff_t k) { return !(std::abs(x[k]) <= bound); }))
    return n;
  for (std::ptrdiff_t k = 0; k < count; ++k)
    if (!(std::abs(x[k]) <= bound))
      return static_cast<int>(k / 3);
  return n;
}

} // namespace cellflow
