#include "System.hpp"

#include "utils/errors.hpp"

#include <cmath>
#include <sstream>

namespace cellflow {

System::System(Vector3d const &box_l, double time_step) : m_box_l(box_l) {
  require(box_l.allFinite() && (box_l.array() > 0.).all(), "System", "box_l",
          "three positive lengths", box_l.transpose());
  set_time_step(time_step);
}

void System::set_time_step(double dt) {
  require(std::isfinite(dt) && dt > 0., "System", "time_step", "> 0", dt);
  m_time_step = dt;
  if (m_lb)
    lb_interval(); // validates tau against the new time step
}

int System::lb_interval() const {
  double const ratio = m_lb->params().tau / m_time_step;
  long const k = std::lround(ratio);
  std::ostringstream allowed;
  allowed << "an integer multiple of time_step = " << m_time_step;
  require(k >= 1 && std::abs(ratio - k) < 1e-9 * ratio, "LBFluid", "tau", allowed.str().c_str(),
          m_lb->params().tau);
  return static_cast<int>(k);
}

void System::set_lb(std::shared_ptr<lb::LBFluid> fluid) {
  if (fluid) {
    Vector3d const diff = fluid->box_l() - m_box_l;
    require(diff.norm() < 1e-9 * m_box_l.norm(), "System", "lb",
            "an LB fluid whose lattice covers box_l", fluid->box_l().transpose());
  }
  auto previous = std::move(m_lb);
  m_lb = std::move(fluid);
  if (m_lb) {
    try {
      lb_interval();
    } catch (...) {
      m_lb = std::move(previous);
      throw;
    }
  }
}

void System::integrate(long long n) {
  require(n >= 0, "Integrator.run", "steps", ">= 0", n);
  int const interval = m_lb ? lb_interval() : 1;
  for (long long i = 0; i < n; ++i) {
    if (m_lb && m_steps % interval == 0)
      m_lb->step();
    ++m_steps;
    m_time += m_time_step;
  }
}

} // namespace cellflow
