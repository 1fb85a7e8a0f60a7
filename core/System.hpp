/// @file The simulation state and its time loop.
#pragma once

#include "lb/LBFluid.hpp"
#include "utils/Vector.hpp"

#include <memory>

namespace cellflow {

class System {
public:
  /// @throws std::invalid_argument for a non-positive box or time step.
  System(Vector3d const &box_l, double time_step);

  Vector3d const &box_l() const { return m_box_l; }
  double time_step() const { return m_time_step; }
  void set_time_step(double dt);
  double time() const { return m_time; }
  long long steps() const { return m_steps; }

  /// Attaches an LB fluid; its tau must be a multiple of the time step and its
  /// lattice must cover the box.
  void set_lb(std::shared_ptr<lb::LBFluid> fluid);
  std::shared_ptr<lb::LBFluid> const &lb() const { return m_lb; }

  /// Advances the system by @p n time steps; the LB fluid steps every tau/dt.
  void integrate(long long n);

private:
  int lb_interval() const;

  Vector3d m_box_l;
  double m_time_step;
  double m_time = 0.;
  long long m_steps = 0;
  std::shared_ptr<lb::LBFluid> m_lb;
};

} // namespace cellflow
