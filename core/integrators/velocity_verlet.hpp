/// @file Velocity-Verlet half steps (the paper's eq. 5 integrated as in ESPResSo).
/// Fixed coordinates keep their position and velocity.
#pragma once

#include "particles/Particles.hpp"
#include "utils/parallel.hpp"

namespace cellflow::integrators {

/// v(t + dt/2) = v(t) + F(t) dt / (2m);  x(t + dt) = x(t) + v(t + dt/2) dt.
inline void propagate_vel_pos(Particles &p, double dt) {
  parallel_for(p.size(), [&](int i) {
    for (int d = 0; d < 3; ++d) {
      if (p.fixed(i, d))
        continue;
      p.vel[i][d] += 0.5 * dt * p.force[i][d] / p.mass[i];
      p.pos[i][d] += dt * p.vel[i][d];
    }
  });
}

/// v(t + dt) = v(t + dt/2) + F(t + dt) dt / (2m).
inline void propagate_vel(Particles &p, double dt) {
  parallel_for(p.size(), [&](int i) {
    for (int d = 0; d < 3; ++d)
      if (!p.fixed(i, d))
        p.vel[i][d] += 0.5 * dt * p.force[i][d] / p.mass[i];
  });
}

} // namespace cellflow::integrators
