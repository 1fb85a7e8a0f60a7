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

System::System(Vector3d const &box_l, double time_step)
    : m_box_l(box_l), m_split(communication::Communicator::world().size() > 1) {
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
  set_up_changed();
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
  set_up_changed();
  m_domain.forget(); // the blocks and the stencils' reach
}

void System::clear_particles() {
  m_particles = Particles{};
  m_cells.clear();
  m_domain.forget();
  set_up_changed();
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
  set_up_changed();
  m_domain.forget();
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
  set_up_changed();
  m_domain.forget();
  m_contacts.invalidate();
}

namespace {
bonded::CellView view_of(oif::Cell const &c, Particles &p) {
  return {c.type->mesh(), c.type->reference(), p.pos.data() + c.first_particle,
          p.vel.data() + c.first_particle, p.force.data() + c.first_particle};
}
} // namespace

bonded::CellView System::cell_view(int id) const {
  // The force terms only write through `force`; the const_cast is confined to
  // this view, which the callers use to read or to fill forces of their own.
  return view_of(cell(id), const_cast<Particles &>(m_particles));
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
  set_up_changed();
  m_domain.forget(); // the reach
}

void System::set_membrane_contact(int type1, int type2, nonbonded::SoftSphere const &ia) {
  require(ia.range() < 0.5 * m_box_l.minCoeff(), "membrane_contact", "cutoff + offset",
          "< half the smallest box length", ia.range());
  m_contacts.set(type1, type2, ia);
  set_up_changed();
  m_domain.forget(); // the reach
}

int System::add_constraint(std::shared_ptr<shapes::Shape const> shape, int particle_type) {
  set_up_changed();
  return m_nonbonded.add_constraint(std::move(shape), particle_type);
}

void System::set_langevin(std::optional<Langevin> thermostat) {
  m_langevin = std::move(thermostat);
  set_up_changed();
}

void System::set_lb_coupling(std::optional<coupling::LBCoupling> lb_coupling) {
  m_lb_coupling = std::move(lb_coupling);
  set_up_changed();
  m_domain.forget(); // the stencils' reach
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

void System::add_membrane_forces(Particles &p) {
  // Each cell writes the forces of its own nodes only. With several ranks,
  // each computes its own cells; the ghosts get their forces from their owners.
  auto const &cells = work_cells();
  int const n_cells = static_cast<int>(cells.size());
  auto const own = [&](int id) { return !m_split || m_domain.own_cell[id]; };
  // Consecutive cells of one type go in batches of CellBatch::lanes, one cell
  // per vector lane (bit for bit the forces of one cell at a time), the rest
  // one by one: a task is a batch's first cell, or -1 - id for one cell.
  constexpr int lanes = bonded::CellBatch::lanes;
  m_membrane_tasks.clear();
  for (int id = 0; id < n_cells;) {
    if (!own(id)) {
      ++id;
      continue;
    }
    int run_end = id + 1;
    while (run_end < n_cells && own(run_end) && cells[run_end].type == cells[id].type)
      ++run_end;
    for (; id + lanes <= run_end; id += lanes)
      m_membrane_tasks.push_back(id);
    for (; id < run_end; ++id)
      m_membrane_tasks.push_back(-1 - id);
  }
  auto const membrane = [&](int task) {
    int const id = task >= 0 ? task : -1 - task;
    auto const &terms = cells[id].type->interactions();
    if (task < 0) {
      bonded::add_forces(terms, view_of(cells[id], p));
      return;
    }
    static_assert(lanes == 8, "one view per lane below");
    auto const view = [&](int k) { return view_of(cells[id + k], p); };
    std::array<bonded::CellView, lanes> const views{view(0), view(1), view(2), view(3),
                                                    view(4), view(5), view(6), view(7)};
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
}

void System::agree(std::string const &error) const {
  auto const &comm = communication::Communicator::world();
  int const reporter = comm.min(error.empty() ? comm.size() : comm.rank());
  if (reporter == comm.size())
    return;
  std::string message = error;
  if (comm.size() > 1 && message.find(" [found by rank ") == std::string::npos)
    message +=
        " [found by rank " + std::to_string(reporter) + " of " + std::to_string(comm.size()) + "]";
  throw SimulationError(comm.broadcast(message, reporter));
}

int System::n_held() const {
  return m_split ? m_domain.particles.size() : m_particles.size();
}

void System::distribute() {
  if (!m_split || m_domain.distributed())
    return;
  // Each rank's block: its lattice block, or without a fluid an even split
  // of the box over the grid of ranks.
  auto const &comm = communication::Communicator::world();
  std::vector<Decomposition::Block> blocks(static_cast<std::size_t>(comm.size()));
  Vector3i const grid = communication::rank_grid(comm.size(), {0, 0, 0});
  for (int r = 0; r < comm.size(); ++r) {
    if (m_lb) {
      auto const [first, end] = m_lb->rank_block(r);
      blocks[r] = {first.cast<double>() * m_lb->params().agrid,
                   end.cast<double>() * m_lb->params().agrid};
      continue;
    }
    Vector3d const at(r % grid[0], r / grid[0] % grid[1], r / (grid[0] * grid[1]));
    blocks[r] = {m_box_l.cwiseProduct(at).cwiseQuotient(grid.cast<double>()),
                 m_box_l.cwiseProduct(at + Vector3d::Ones()).cwiseQuotient(grid.cast<double>())};
  }
  double const reach = std::max(m_nonbonded.max_pair_range(), m_contacts.max_range());
  // A stencil reaches half a lattice spacing beyond a block's nodes; the
  // margin of a lattice spacing lets the cells move that far before the
  // particles are distributed again.
  double const agrid = m_lb ? m_lb->params().agrid : 0.;
  double const halo = m_lb_coupling && m_lb ? agrid : 0.;
  double const margin = agrid > 0. ? agrid : std::max(reach, 1e-3 * m_box_l.minCoeff());
  m_domain.distribute(m_particles, m_cells, blocks, m_box_l, reach, halo, margin);
  // the lists hold indices of the former store
  m_nonbonded.invalidate_pairs();
  m_contacts.invalidate();
}

void System::collect() {
  if (!m_split)
    return;
  m_domain.collect(m_particles);
  if (!m_constraint_forces_summed) {
    m_nonbonded.sum_constraint_forces(communication::Communicator::world());
    m_constraint_forces_summed = true;
  }
}

void System::force_calc(long long step, bool spread_to_fluid) {
  // A failure below leaves partial forces: they must be recomputed next time.
  m_forces_valid = false;
  auto const &comm = communication::Communicator::world();
  auto const lost_message = [&](Particles const &p, int i) {
    std::ostringstream msg;
    msg << "particle " << p.id_of(i) << " (cell " << p.cell[i] << ") is at " << p.pos[i].transpose()
        << " at step " << step << ": the run has become unstable (time step too large?)";
    return msg.str();
  };
  auto const broken_message = [&](Particles const &p, int i) {
    std::ostringstream msg;
    msg << "non-finite force on particle " << p.id_of(i) << " (cell " << p.cell[i] << ") at step "
        << step << "; the membrane is probably broken (time step too large?)";
    return msg.str();
  };
  double const far = 1e12 * m_box_l.maxCoeff();
  {
    Particles const &p = work();
    int const lost = first_not_within(p.pos, far);
    agree(lost < p.size() ? lost_message(p, lost) : std::string());
  }
  // the particles moved too far for their ghosts: distributed again
  if (m_split && comm.any(m_domain.moved_too_far())) {
    m_domain.collect(m_particles); // (the wall forces are summed at the end of the run)
    m_domain.forget();
    distribute();
  }
  auto &p = work();
  int const n = p.size();
  std::string error; // (the ranks must agree on an error before the exchanges)
  try {
    p.force.resize(p.ext_force.size());
    // on the threads: a serial copy would keep the other threads waiting
    parallel_for(n, [&](int i) { p.force[i] = p.ext_force[i]; });
    add_membrane_forces(p);
    m_constraint_forces_summed = !m_split; // (each rank adds its own particles')
    m_nonbonded.add_forces(p, m_box_l, m_split ? m_domain.own.data() : nullptr);
    // When every rank holds every cell, the ranks share out the contacts
    // as outside a run; else each does those of its own cells.
    bool const own_contacts = m_split && !m_domain.everywhere();
    m_contacts.add_forces(p, work_cells(), m_box_l,
                          own_contacts ? communication::Communicator::self() : comm,
                          own_contacts ? &m_domain.own_cell : nullptr);
    if (m_langevin)
      m_langevin->add_forces(p, step, m_time_step);
  } catch (SimulationError const &e) {
    if (!m_split)
      throw;
    error = e.what();
  }
  agree(error);
  if (m_split) // the ghosts' forces from their owners
    m_domain.share(p.force.data(), n, m_domain.owner.data(), nullptr);
  if (m_lb_coupling && m_lb)
    m_lb_coupling->add_forces(p, *m_lb, m_time_step, spread_to_fluid,
                              [&](Vector3d *f, int items, int const *owner, int const *particle) {
                                m_domain.share(f, items, owner, particle);
                              });
  int const broken = first_not_within(p.force, DBL_MAX); // not finite
  agree(broken < n ? broken_message(p, broken) : std::string());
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
  m_domain.forget();
}

void System::compute_forces() {
  distribute();
  try {
    force_calc(m_steps, false);
  } catch (SimulationError const &) {
    collect();
    throw;
  }
  collect();
}

void System::integrate(long long n) {
  require(n >= 0, "Integrator.run", "steps", ">= 0", n);
  int const interval = m_lb ? lb_interval() : 1;
  check_explicit_stability();
  bool const particles = m_particles.size() > 0;
  if (particles)
    distribute();
  try {
    // Forces at the start of a run: the fluid has already received the
    // reaction of the last coupling force, so this one is not spread again.
    if (particles && !m_forces_valid)
      force_calc(m_steps, false);
    // Within the run, the last half kick of a step and the first of the
    // next are one pass over the particles (bit for bit the two in turn).
    if (particles && n > 0)
      integrators::propagate_vel_pos(work(), m_time_step);
    for (long long i = 0; i < n; ++i) {
      if (particles)
        force_calc(m_steps + 1, true);
      if (m_lb && m_steps % interval == 0)
        m_lb->step();
      if (particles) {
        if (i + 1 < n)
          integrators::propagate_vel_then_vel_pos(work(), m_time_step);
        else
          integrators::propagate_vel(work(), m_time_step);
      }
      ++m_steps;
      m_time += m_time_step;
    }
  } catch (SimulationError const &) {
    if (particles) // raised on every rank at once
      collect();
    throw;
  }
  if (particles)
    collect();
}

} // namespace cellflow
