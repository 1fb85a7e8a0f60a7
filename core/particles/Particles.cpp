#include "particles/Particles.hpp"

#include "utils/errors.hpp"

#include <cmath>

namespace cellflow {

void Particles::validate(Vector3d const &p, Vector3d const &v, double m, int t) {
  require(p.allFinite(), "Particle", "pos", "finite", p.transpose());
  require(v.allFinite(), "Particle", "v", "finite", v.transpose());
  require(std::isfinite(m) && m > 0., "Particle", "mass", "> 0", m);
  require(t >= 0, "Particle", "type", ">= 0", t);
}

int Particles::add(Vector3d const &p, Vector3d const &v, double m, int t, int c) {
  validate(p, v, m, t);
  pos.push_back(p);
  vel.push_back(v);
  force.push_back(Vector3d::Zero());
  ext_force.push_back(Vector3d::Zero());
  mass.push_back(m);
  type.push_back(t);
  cell.push_back(c);
  fix.push_back(0);
  return size() - 1;
}

void Particles::check_id(int id, char const *what) const {
  if (id < 0 || id >= size())
    require(false, "Particles", what, ("a particle id in 0.." + std::to_string(size() - 1)).c_str(),
            id);
}

} // namespace cellflow
