#include "integrators/Langevin.hpp"

#include "utils/errors.hpp"
#include "utils/parallel.hpp"

#include <cmath>
#include <sstream>

namespace cellflow {

namespace {
std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}
/// Uniform in (0, 1), never 0.
double to_unit(std::uint64_t x) {
  return (static_cast<double>(x >> 11) + 0.5) * 0x1.0p-53;
}
} // namespace

Langevin::Langevin(double kT_, double gamma_, std::uint64_t seed_)
    : kT(kT_), gamma(gamma_), seed(seed_) {
  require(std::isfinite(kT) && kT >= 0., "Langevin", "kT", ">= 0", kT);
  require(std::isfinite(gamma) && gamma > 0., "Langevin", "gamma", "> 0", gamma);
}

double Langevin::gaussian(long long step, int particle, int component) const {
  std::uint64_t const key = splitmix64(
      splitmix64(splitmix64(seed) ^ static_cast<std::uint64_t>(step)) ^
      (static_cast<std::uint64_t>(particle) << 2 | static_cast<std::uint64_t>(component)));
  double const u1 = to_unit(key), u2 = to_unit(splitmix64(key));
  return std::sqrt(-2. * std::log(u1)) * std::cos(2. * 3.14159265358979323846 * u2);
}

void Langevin::check_stability(Particles const &p, double dt) const {
  for (int i = 0; i < p.size(); ++i) {
    double const ratio = gamma * dt / p.mass[i];
    if (ratio < 2.)
      continue;
    std::ostringstream msg;
    msg << "Langevin: gamma * time_step / mass = " << ratio << " for particle " << i << " (gamma "
        << gamma << ", time_step " << dt << ", mass " << p.mass[i]
        << "); the explicit friction step needs < 2";
    throw StabilityError(msg.str());
  }
}

void Langevin::add_forces(Particles &p, long long step, double dt) const {
  double const noise = std::sqrt(2. * gamma * kT / dt);
  parallel_for(p.size(), [&](int i) {
    for (int d = 0; d < 3; ++d) {
      if (p.fixed(i, d))
        continue;
      p.force[i][d] -= gamma * p.vel[i][d];
      if (noise > 0.)
        p.force[i][d] += noise * gaussian(step, p.id_of(i), d);
    }
  });
}

} // namespace cellflow
