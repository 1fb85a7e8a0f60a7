#include "utils/stream_triad.hpp"

#include "utils/aligned_vector.hpp"

#include <algorithm>
#include <chrono>

namespace cellflow::utils {

double stream_triad_bandwidth(std::size_t n, int repeats) {
  aligned_vector<double> a(n), b(n), c(n);
  auto const size = static_cast<std::ptrdiff_t>(n);
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t i = 0; i < size; ++i) {
    a[i] = 0.;
    b[i] = 1.;
    c[i] = 2.;
  }
  double best = 1e300;
  double const scalar = 3.;
  for (int r = 0; r < repeats; ++r) {
    auto const start = std::chrono::steady_clock::now();
#pragma omp parallel for simd schedule(static)
    for (std::ptrdiff_t i = 0; i < size; ++i)
      a[i] = b[i] + scalar * c[i];
    std::chrono::duration<double> const dt = std::chrono::steady_clock::now() - start;
    best = std::min(best, dt.count());
    std::swap(a, b);
  }
  return 24. * static_cast<double>(n) / best;
}

double stream_update_bandwidth(std::size_t n, int repeats) {
  aligned_vector<double> a(n);
  auto const size = static_cast<std::ptrdiff_t>(n);
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t i = 0; i < size; ++i)
    a[i] = 1.;
  double best = 1e300;
  for (int r = 0; r < repeats; ++r) {
    auto const start = std::chrono::steady_clock::now();
#pragma omp parallel for simd schedule(static)
    for (std::ptrdiff_t i = 0; i < size; ++i)
      a[i] = 0.999 * a[i] + 1e-3;
    std::chrono::duration<double> const dt = std::chrono::steady_clock::now() - start;
    best = std::min(best, dt.count());
  }
  return 16. * static_cast<double>(n) / best;
}

} // namespace cellflow::utils
