/// @file Velocity-Verlet half steps (the paper's eq. 5 integrated as in ESPResSo).
/// Fixed coordinates keep their position and velocity.
#pragma once

#include "particles/Particles.hpp"
#include "utils/parallel.hpp"

#include <algorithm>

namespace cellflow::integrators {

// Without fixed coordinates (the usual case) the half steps loop over the raw
// arrays (a Vector3d is three contiguous doubles), which vectorises; the
// per-coordinate test of the general loop kept GCC to scalar code with
// branches (and, through the vectors' own pointers, reloads after each store).

inline bool any_fixed(Particles const &p) {
  return std::any_of(p.fix.begin(), p.fix.end(), [](std::uint8_t f) { return f != 0; });
}

/// v(t + dt/2) = v(t) + F(t) dt / (2m);  x(t + dt) = x(t) + v(t + dt/2) dt.
inline void propagate_vel_pos(Particles &p, double dt) {
  if (p.size() == 0) // (a rank's store may be empty)
    return;
  if (any_fixed(p)) {
    parallel_for(p.size(), [&](int i) {
      for (int d = 0; d < 3; ++d) {
        if (p.fixed(i, d))
          continue;
        p.vel[i][d] += 0.5 * dt * p.force[i][d] / p.mass[i];
        p.pos[i][d] += dt * p.vel[i][d];
      }
    });
    return;
  }
  double *x = p.pos.data()->data(), *v = p.vel.data()->data();
  double const *f = p.force.data()->data(), *m = p.mass.data();
  parallel_for_simd(p.size(), [=](int i) { // (a loop over d stays scalar)
    v[3 * i] += 0.5 * dt * f[3 * i] / m[i];
    v[3 * i + 1] += 0.5 * dt * f[3 * i + 1] / m[i];
    v[3 * i + 2] += 0.5 * dt * f[3 * i + 2] / m[i];
    x[3 * i] += dt * v[3 * i];
    x[3 * i + 1] += dt * v[3 * i + 1];
    x[3 * i + 2] += dt * v[3 * i + 2];
  });
}

/// v(t + dt) = v(t + dt/2) + F(t + dt) dt / (2m).
inline void propagate_vel(Particles &p, double dt) {
  if (p.size() == 0)
    return;
  if (any_fixed(p)) {
    parallel_for(p.size(), [&](int i) {
      for (int d = 0; d < 3; ++d)
        if (!p.fixed(i, d))
          p.vel[i][d] += 0.5 * dt * p.force[i][d] / p.mass[i];
    });
    return;
  }
  double *v = p.vel.data()->data();
  double const *f = p.force.data()->data(), *m = p.mass.data();
  parallel_for_simd(p.size(), [=](int i) { // (a loop over d stays scalar)
    v[3 * i] += 0.5 * dt * f[3 * i] / m[i];
    v[3 * i + 1] += 0.5 * dt * f[3 * i + 1] / m[i];
    v[3 * i + 2] += 0.5 * dt * f[3 * i + 2] / m[i];
  });
}

/// propagate_vel() of one step and propagate_vel_pos() of the next in one
/// pass over the arrays (they follow each other within a run): bit for bit
/// the two in turn.
inline void propagate_vel_then_vel_pos(Particles &p, double dt) {
  if (p.size() == 0)
    return;
  if (any_fixed(p)) {
    propagate_vel(p, dt);
    propagate_vel_pos(p, dt);
    return;
  }
  double *x = p.pos.data()->data(), *v = p.vel.data()->data();
  double const *f = p.force.data()->data(), *m = p.mass.data();
  parallel_for_simd(p.size(), [=](int i) {
    for (int d = 0; d < 3; ++d) {
      double const kick = 0.5 * dt * f[3 * i + d] / m[i];
      v[3 * i + d] = (v[3 * i + d] + kick) + kick;
      x[3 * i + d] += dt * v[3 * i + d];
    }
  });
}

} // namespace cellflow::integrators
