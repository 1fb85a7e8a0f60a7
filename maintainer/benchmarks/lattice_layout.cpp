// What another layout of the populations would give the coupling's moments.
//
// LBFluid keeps the populations as 19 arrays (SoA). The interpolation reads the
// touched nodes' populations in runs of up to eight nodes (one vector load of
// each array per run, LBFluid::interpolate_velocities). This benchmark times
// that pass on a suspension-like set of touched nodes, against the same pass on
// a blocked layout (AoSoA: the 19 directions of eight consecutive nodes in 19
// contiguous cache lines), in the same run. Before each pass both sweep their
// whole lattice and 64 MB of other arrays, as a coupled step's kernel and
// particle passes do.
//
// The touched set: `cells` flattened spheres (radius 3.9, 374 points each, the
// 8 stencil nodes of each point) on a jittered grid in an L^3 periodic lattice.
//
// Build and run (after configuring ./build):
//   cmake --build build --target lattice_layout_benchmark
//   ./build/lattice_layout_benchmark 60 100    # the 100-RBC suspension's lattice
//   ./build/lattice_layout_benchmark 120 400   # about the 400's
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <vector>

namespace {
typedef double Lanes8 __attribute__((vector_size(64)));
constexpr int Q = 19;

/// velocity and 1/density of lane @p l from the populations @p n (as LBFluid)
void moments(Lanes8 const *n, int l, double *out) {
  Lanes8 rho = 1. + n[0];
  for (int i = 1; i < Q; ++i)
    rho += n[i];
  Lanes8 const jx = n[1] - n[2] + n[7] - n[8] + n[9] - n[10] + n[11] - n[12] + n[13] - n[14];
  Lanes8 const jy = n[3] - n[4] + n[7] - n[8] - n[9] + n[10] + n[15] - n[16] + n[17] - n[18];
  Lanes8 const jz = n[5] - n[6] + n[11] - n[12] - n[13] + n[14] + n[15] - n[16] - n[17] + n[18];
  Lanes8 const inv = 1. / rho;
  out[0] = jx[l] * inv[l], out[1] = jy[l] * inv[l], out[2] = jz[l] * inv[l], out[3] = inv[l];
}

/// the touched nodes (padded indices, sorted, unique) of @p cells shells in L^3
std::vector<std::ptrdiff_t> touched_nodes(int L, int cells) {
  int const P = L + 2; // with the ghost layers
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> jitter(-1., 1.);
  int const per = static_cast<int>(std::ceil(std::cbrt(static_cast<double>(cells))));
  auto const wrap = [L](int i) { return (i % L + L) % L + 1; };
  std::vector<std::ptrdiff_t> nodes;
  for (int cell = 0; cell < cells; ++cell) {
    double const c[3] = {(cell % per + 0.5) * L / per + jitter(rng),
                         (cell / per % per + 0.5) * L / per + jitter(rng),
                         (cell / per / per + 0.5) * L / per + jitter(rng)};
    for (int k = 0; k < 374; ++k) {
      double const z = 1. - 2. * (k + 0.5) / 374., r = std::sqrt(1. - z * z), phi = 2.39996323 * k;
      double const x[3] = {c[0] + 3.9 * r * std::cos(phi), c[1] + 3.9 * r * std::sin(phi),
                           c[2] + 3.9 * 0.35 * z};
      int lower[3];
      for (int a = 0; a < 3; ++a)
        lower[a] = static_cast<int>(std::floor(x[a] - 0.5));
      for (int d = 0; d < 8; ++d)
        nodes.push_back(wrap(lower[0] + (d & 1)) +
                        P * (wrap(lower[1] + (d >> 1 & 1)) +
                             static_cast<std::ptrdiff_t>(P) * wrap(lower[2] + (d >> 2))));
    }
  }
  std::sort(nodes.begin(), nodes.end());
  nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
  return nodes;
}

double *aligned(std::vector<double> &v) {
  auto const at = (reinterpret_cast<std::uintptr_t>(v.data()) + 63) & ~std::uintptr_t{63};
  return reinterpret_cast<double *>(at);
}
} // namespace

int main(int argc, char **argv) {
  int const L = argc > 1 ? std::atoi(argv[1]) : 60;
  int const cells = argc > 2 ? std::atoi(argv[2]) : 100;
  if (L < 8 || cells < 1) {
    std::fprintf(stderr, "usage: %s [L >= 8] [cells >= 1]\n", argv[0]);
    return 2;
  }
  std::ptrdiff_t const P = L + 2, N = (P * P * P + 7) / 8 * 8 + 8; // (a block beyond the last)
  std::vector<std::ptrdiff_t> const nodes = touched_nodes(L, cells);
  std::vector<std::ptrdiff_t> runs; // the first node of each run of nodes within 8 indices
  for (std::ptrdiff_t node : nodes)
    if (runs.empty() || node - runs.back() >= 8)
      runs.push_back(node);
  int const R = static_cast<int>(runs.size());
  std::printf("lattice %d^3 (%.0f MB of populations), %d cells: %zu touched nodes, %d runs\n", L,
              Q * N * 8e-6, cells, nodes.size(), R);
  std::vector<double> soa_store(Q * N + 8, 0.01), blocked_store(Q * N + 8, 0.01);
  std::vector<double> other(8 << 20, 1.);
  double *const soa = aligned(soa_store), *const blocked = aligned(blocked_store);
  std::vector<double> out(4 * static_cast<std::size_t>(R));
  auto const best_of = [&](double *lattice, auto &&pass) {
    double best = 1e9;
    for (int rep = 0; rep < 9; ++rep) {
      for (std::ptrdiff_t k = 0; k < Q * N; ++k) // the kernel's sweep
        lattice[k] = lattice[k] * 0.9999999 + 1e-9;
      for (double &x : other) // the particles' passes
        x += 1e-9;
      auto const start = std::chrono::steady_clock::now();
      pass();
      std::chrono::duration<double> const t = std::chrono::steady_clock::now() - start;
      best = std::min(best, t.count());
    }
    return best;
  };
  constexpr int ahead = 3; // runs prefetched ahead, as LBFluid
  // SoA (LBFluid): node g of direction i at soa[i N + g]; one unaligned load
  // per array serves the run
  double const t_soa = best_of(soa, [&] {
    for (int r = 0; r < R; ++r) {
      if (r + ahead < R)
        for (int i = 0; i < Q; ++i) {
          __builtin_prefetch(soa + i * N + runs[r + ahead]);
          __builtin_prefetch(soa + i * N + runs[r + ahead] + 7);
        }
      Lanes8 n[Q];
      for (int i = 0; i < Q; ++i)
        std::memcpy(&n[i], soa + i * N + runs[r], sizeof(Lanes8));
      moments(n, 0, &out[4 * r]);
    }
  });
  // blocked: node g of direction i at blocked[(g / 8 Q + i) 8 + g % 8]; a run
  // not starting on a block edge also needs the next block
  double const t_blocked = best_of(blocked, [&] {
    for (int r = 0; r < R; ++r) {
      if (r + ahead < R) {
        double const *const next = blocked + runs[r + ahead] / 8 * Q * 8;
        for (int line = 0; line < 2 * Q; ++line)
          __builtin_prefetch(next + 8 * line);
      }
      auto const *const block = reinterpret_cast<Lanes8 const *>(blocked + runs[r] / 8 * Q * 8);
      moments(block, static_cast<int>(runs[r] % 8), &out[4 * r]);
      if (runs[r] % 8 != 0)
        moments(block + Q, 0, &out[4 * r]);
    }
  });
  std::printf("19 arrays (LBFluid) %.3f ms (%.1f ns per run)\n", t_soa * 1e3, t_soa / R * 1e9);
  std::printf("blocks of 8 nodes   %.3f ms (%.1f ns per run)\n", t_blocked * 1e3,
              t_blocked / R * 1e9);
  std::printf("(checksum %g)\n", out[0] + out[4 * static_cast<std::size_t>(R) - 1]);
  return 0;
}
