#include "System.hpp"

#include "communication/Communicator.hpp"
#include "integrators/velocity_verlet.hpp"
#include "utils/errors.hpp"
#include "utils/parallel.hpp"

#include <algorithm>
#include <array>
#include <cfloat>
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
  double const previous = m_time_step;
  m_time_step = dt;
  if (m_lb) {
    try {
      lb_interval(); // validates tau against the new time step
    } catch (...) {
      m_time_step = previous;
      throw;
    }
  }
  m_forces_valid = false;
}

int System::lb_interval() const {
  double const ratio = m_lb->params().tau / m_time_step;
  long const k = std::lround(ratio);
  std::ostringstream allowed;
  allowed << "an integer multiple of time_step = " << m_time_step;
  require(k >= 1 && k <= 1000000 && std::abs(ratio - k) < 1e-9 * ratio, "LBFluid", "tau",
          allowed.str().c_str(), m_lb->params().tau);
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
  m_forces_valid = false;
}

void System::clear_particles() {
  m_particles = Particles{};
  m_cells.clear();
  m_forces_valid = false;
  m_nonbonded.invalidate_pairs();
  m_contacts.invalidate();
}

int System::add_cell(std::shared_ptr<oif::CellType const> type, Vector3d const &origin,
                     Eigen::Matrix3d const &rotation, double node_mass, int particle_type) {
  require(static_cast<bool>(type), "OifCell", "cell_type", "an OifCellType", "None");
  require(origin.allFinite(), "OifCell", "origin", "finite", origin.transpose());
  require(rotation.allFinite() &&
              (rotation * rotation.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-9 &&
              rotation.determinant() > 0.,
          "OifCell", "rotate", "a proper rotation", rotation.determinant());
  require(std::isfinite(node_mass) && node_mass > 0., "OifCell", "particle_mass", "> 0", node_mass);
  require(particle_type >= 0, "OifCell", "particle_type", ">= 0", particle_type);
  int const id = n_cells();
  int const first = m_particles.size();
  for (auto const &node : type->mesh().nodes())
    m_particles.add(rotation * node + origin, Vector3d::Zero(), node_mass, particle_type, id);
  m_cells.push_back({std::move(type), first});
  m_forces_valid = false;
  m_contacts.invalidate();
  return id;
}

oif::Cell const &System::cell(int id) const {
  if (id < 0 || id >= n_cells())
    require(false, "System", "cell", ("a cell id in 0.." + std::to_string(n_cells() - 1)).c_str(),
            id);
  return m_cells[id];
}

void System::set_cell_type(int id, std::shared_ptr<oif::CellType const> type) {
  require(static_cast<bool>(type), "OifCell", "cell_type", "an OifCellType", "None");
  auto const &old = cell(id).type->mesh();
  require(type->mesh().n_nodes() == old.n_nodes() && type->mesh().triangles() == old.triangles(),
          "OifCell", "cell_type", "a type with the same mesh (nodes and triangles)",
          type->mesh().n_nodes());
  m_cells[id].type = std::move(type);
  m_forces_valid = false;
  m_contacts.invalidate();
}

bonded::CellView System::cell_view(int id) const {
  auto const &c = cell(id);
  // The force terms only write through `force`; the const_cast is confined to
  // this view, which compute_forces() uses on the system's own arrays.
  auto &p = const_cast<Particles &>(m_particles);
  return {c.type->mesh(), c.type->reference(), p.pos.data() + c.first_particle,
          p.vel.data() + c.first_particle, p.force.data() + c.first_particle};
}

std::vector<Vector3d> System::cell_elastic_forces(int id) const {
  auto const view = cell_view(id);
  std::vector<Vector3d> forces(view.mesh.n_nodes(), Vector3d::Zero());
  bonded::CellView const local{view.mesh, view.reference, view.pos, view.vel, forces.data()};
  bonded::add_forces(cell(id).type->interactions(), local);
  return forces;
}

double System::bonded_energy() const {
  double energy = 0.;
  for (int id = 0; id < n_cells(); ++id)
    for (auto const &ia : m_cells[id].type->interactions())
      energy += bonded::energy(ia, cell_view(id));
  return energy;
}

void System::set_soft_sphere(int type1, int type2, nonbonded::SoftSphere const &ia) {
  require(ia.range() < 0.5 * m_box_l.minCoeff(), "SoftSphere", "cutoff + offset",
          "< half the smallest box length", ia.range());
  m_nonbonded.set_soft_sphere(type1, type2, ia);
  m_forces_valid = false;
}

void System::set_membrane_contact(int type1, int type2, nonbonded::SoftSphere const &ia) {
  require(ia.range() < 0.5 * m_box_l.minCoeff(), "membrane_contact", "cutoff + offset",
          "< half the smallest box length", ia.range());
  m_contacts.set(type1, type2, ia);
  m_forces_valid = false;
}

int System::add_constraint(std::shared_ptr<shapes::Shape const> shape, int particle_type) {
  m_forces_valid = false;
  return m_nonbonded.add_constraint(std::move(shape), particle_type);
}

void System::set_langevin(std::optional<Langevin> thermostat) {
  m_langevin = std::move(thermostat);
  m_forces_valid = false;
}

void System::set_lb_coupling(std::optional<coupling::LBCoupling> lb_coupling) {
  m_lb_coupling = std::move(lb_coupling);
  m_forces_valid = false;
}

void System::check_explicit_stability() const {
  if (m_lb_coupling) {
    require(static_cast<bool>(m_lb), "LB coupling", "LB_fluid",
            "attached to the system (system.lb)", "None");
    m_lb_coupling->check_stability(m_particles, m_lb->params(), m_time_step);
  }
  if (m_langevin)
    m_langevin->check_stability(m_particles, m_time_step);
}

std::vector<int> System::cell_ranks() const {
  int const ranks = communication::Communicator::world().size();
  std::vector<int> rank(m_cells.size(), 0);
  if (ranks == 1)
    return rank;
  // rank r takes the cells whose first node falls in [r, r + 1) * nodes / ranks
  long long nodes = 0;
  for (auto const &c : m_cells)
    nodes += c.type->mesh().n_nodes();
  long long before = 0;
  int r = 0;
  for (std::size_t id = 0; id < m_cells.size(); ++id) {
    while (r + 1 < ranks && before >= nodes * (r + 1) / ranks)
      ++r;
    rank[id] = r;
    before += m_cells[id].type->mesh().n_nodes();
  }
  return rank;
}

void System::add_membrane_forces() {
  // Each cell writes the forces of its own nodes only. With several ranks,
  // each computes its share of the cells (every rank holds all particles)
  // and receives the others' forces from their ranks (exact: bit for bit
  // the forces of one rank).
  auto &p = m_particles;
  auto const &comm = communication::Communicator::world();
  std::vector<int> const cell_rank = cell_ranks();
  auto const first = static_cast<int>(
      std::lower_bound(cell_rank.begin(), cell_rank.end(), comm.rank()) - cell_rank.begin());
  auto const end = static_cast<int>(
      std::upper_bound(cell_rank.begin(), cell_rank.end(), comm.rank()) - cell_rank.begin());
  // Consecutive cells of one type go in batches of CellBatch::lanes, one cell
  // per vector lane (bit for bit the forces of one cell at a time), the rest
  // one by one: a task is a batch's first cell, or -1 - id for one cell.
  constexpr int lanes = bonded::CellBatch::lanes;
  m_membrane_tasks.clear();
  for (int id = first; id < end;) {
    int run_end = id + 1;
    while (run_end < end && m_cells[run_end].type == m_cells[id].type)
      ++run_end;
    for (; id + lanes <= run_end; id += lanes)
      m_membrane_tasks.push_back(id);
    for (; id < run_end; ++id)
      m_membrane_tasks.push_back(-1 - id);
  }
  auto const membrane = [&](int task) {
    int const id = task >= 0 ? task : -1 - task;
    auto const &terms = m_cells[id].type->interactions();
    if (task < 0) {
      bonded::add_forces(terms, cell_view(id));
      return;
    }
    static_assert(lanes == 8, "one view per lane below");
    std::array<bonded::CellView, lanes> const views{
        cell_view(id),     cell_view(id + 1), cell_view(id + 2), cell_view(id + 3),
        cell_view(id + 4), cell_view(id + 5), cell_view(id + 6), cell_view(id + 7)};
    bonded::CellBatch const batch(views.data(), bonded::uses_velocities(terms));
    bonded::add_forces(terms, batch);
    batch.store_forces();
  };
  int const n_tasks = static_cast<int>(m_membrane_tasks.size());
  if (n_tasks > 1 && omp_get_max_threads() > 1) {
#pragma omp parallel for schedule(dynamic)
    for (int t = 0; t < n_tasks; ++t)
      membrane(m_membrane_tasks[t]);
  } else {
    for (int t = 0; t < n_tasks; ++t)
      membrane(m_membrane_tasks[t]);
  }
  if (comm.size() == 1 || n_cells() == 0) // (the same on every rank)
    return;
  // rank 0 keeps the external forces of the particles outside cells
  int const n = p.size();
  m_force_owner.resize(static_cast<std::size_t>(n));
  parallel_for(n, [&](int i) {
    int const c = p.cell[i];
    m_force_owner[i] = c >= 0 ? cell_rank[c] : 0;
  });
  comm.share_owned(p.force.data(), static_cast<std::size_t>(n), m_force_owner.data());
}

void System::force_calc(long long step, bool spread_to_fluid) {
  auto &p = m_particles;
  int const n = p.size();
  // A failure below leaves partial forces: they must be recomputed next time.
  m_forces_valid = false;
  double const far = 1e12 * m_box_l.maxCoeff();
  int const lost = first_not_within(p.pos, far);
  if (lost < n) {
    std::ostringstream msg;
    msg << "particle " << lost << " (cell " << p.cell[lost] << ") is at " << p.pos[lost].transpose()
        << " at step " << step << ": the run has become unstable (time step too large?)";
    throw SimulationError(msg.str());
  }
  p.force.resize(p.ext_force.size());
  // on the threads: a serial copy would keep the other threads waiting
  parallel_for(n, [&](int i) { p.force[i] = p.ext_force[i]; });
  add_membrane_forces();
  m_nonbonded.add_forces(p, m_box_l);
  m_contacts.add_forces(p, m_cells, m_box_l);
  if (m_langevin)
    m_langevin->add_forces(p, step, m_time_step);
  if (m_lb_coupling && m_lb)
    m_lb_coupling->add_forces(p, *m_lb, m_time_step, spread_to_fluid);
  int const broken = first_not_within(p.force, DBL_MAX); // not finite
  if (broken < n) {
    std::ostringstream msg;
    msg << "non-finite force on particle " << broken << " (cell " << p.cell[broken] << ") at step "
        << step << "; the membrane is probably broken (time step too large?)";
    throw SimulationError(msg.str());
  }
  m_forces_valid = true;
}

void System::restore(long long steps, double time, std::vector<Vector3d> const &forces) {
  require(steps >= 0, "checkpoint", "steps", ">= 0", steps);
  require(static_cast<int>(forces.size()) == m_particles.size(), "checkpoint", "forces",
          "one per particle", forces.size());
  m_steps = steps;
  m_time = time;
  m_particles.force = forces;
  m_forces_valid = true;
}

void System::compute_forces() {
  force_calc(m_steps, false);
}

void System::integrate(long long n) {
  require(n >= 0, "Integrator.run", "steps", ">= 0", n);
  int const interval = m_lb ? lb_interval() : 1;
  check_explicit_stability();
  bool const particles = m_particles.size() > 0;
  // Forces at the start of a run: the fluid has already received the reaction
  // of the last coupling force, so this one is not spread again.
  if (particles && !m_forces_valid)
    force_calc(m_steps, false);
  for (long long i = 0; i < n; ++i) {
    if (particles) {
      integrators::propagate_vel_pos(m_particles, m_time_step);
      force_calc(m_steps + 1, true);
    }
    if (m_lb && m_steps % interval == 0)
      m_lb->step();
    if (particles)
      integrators::propagate_vel(m_particles, m_time_step);
    ++m_steps;
    m_time += m_time_step;
  }
}

} // namespace cellflow
