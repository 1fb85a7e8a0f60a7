/// @file The simulation state and its time loop.
///
/// One time step (velocity Verlet, ESPResSo's order):
///   v += F dt/(2m); x += v dt          (v at t + dt/2, x at t + dt)
///   F = forces(x(t+dt), v(t+dt/2))     (external, membrane, repulsion, thermostat,
///                                       LB coupling: its reaction acts in the LB step)
///   LB step, every tau/dt steps
///   v += F dt/(2m)                     (v at t + dt)
#pragma once

#include "coupling/LBCoupling.hpp"
#include "integrators/Langevin.hpp"
#include "lb/LBFluid.hpp"
#include "nonbonded_interactions/MembraneContact.hpp"
#include "nonbonded_interactions/NonBonded.hpp"
#include "oif/CellType.hpp"
#include "particles/Decomposition.hpp"
#include "particles/Particles.hpp"
#include "utils/Vector.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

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

  // --- particles ---------------------------------------------------------------
  Particles const &particles() const { return m_particles; }
  /// Write access; marks the forces as out of date, and the pair and
  /// contact lists (a type may change what interacts). @p set_up: false for
  /// a change of velocities, external forces or fixed coordinates only,
  /// which leaves set_up_version() as it is.
  Particles &particles_mut(bool set_up = true) {
    if (set_up)
      set_up_changed();
    else
      m_forces_valid = false;
    m_nonbonded.invalidate_pairs();
    m_contacts.invalidate();
    m_domain.forget();
    return m_particles;
  }

  /// Removes every particle and every cell (the interactions, constraints,
  /// thermostat and fluid stay); the next particle gets id 0 again.
  void clear_particles();

  // --- cells -------------------------------------------------------------------
  /// Places a copy of @p type: node k at rotation * mesh node k + origin, with
  /// the given node mass and particle type. @return the new cell's id.
  int add_cell(std::shared_ptr<oif::CellType const> type, Vector3d const &origin,
               Eigen::Matrix3d const &rotation, double node_mass, int particle_type);
  int n_cells() const { return static_cast<int>(m_cells.size()); }
  std::vector<oif::Cell> const &cells() const { return m_cells; }
  oif::Cell const &cell(int id) const;
  /// Gives cell @p id another type with the same mesh (the same triangles):
  /// its nodes stay where they are, and its membrane now relaxes toward the
  /// new type's reference shape (used to grow cells, see seed_cells()).
  /// @throws std::invalid_argument if the meshes differ.
  void set_cell_type(int id, std::shared_ptr<oif::CellType const> type);
  /// The view the membrane force terms see of cell @p id.
  bonded::CellView cell_view(int id) const;
  /// Membrane forces only (no external, repulsive or thermostat forces) of cell @p id.
  std::vector<Vector3d> cell_elastic_forces(int id) const;
  double bonded_energy() const;

  // --- interactions and thermostat --------------------------------------------
  nonbonded::NonBondedInteractions const &nonbonded() const { return m_nonbonded; }
  /// @throws std::invalid_argument if the interaction reaches beyond half the box.
  void set_soft_sphere(int type1, int type2, nonbonded::SoftSphere const &ia);
  int add_constraint(std::shared_ptr<shapes::Shape const> shape, int particle_type);
  nonbonded::MembraneContacts const &membrane_contacts() const { return m_contacts; }
  /// Node-against-membrane repulsion between the cells of two particle types.
  /// @throws std::invalid_argument if it reaches beyond half the box.
  void set_membrane_contact(int type1, int type2, nonbonded::SoftSphere const &ia);
  /// Verlet skin of the pair list (negative: the default, a quarter of the range).
  /// The membrane contacts keep a Verlet list with the same skin.
  void set_skin(double skin) {
    m_nonbonded.set_skin(skin);
    m_contacts.set_skin(skin);
    m_domain.forget();
  }
  void set_langevin(std::optional<Langevin> thermostat);
  std::optional<Langevin> const &langevin() const { return m_langevin; }
  /// Couples all particles to the LB fluid (needs a fluid when the run starts).
  void set_lb_coupling(std::optional<coupling::LBCoupling> lb_coupling);
  std::optional<coupling::LBCoupling> const &lb_coupling() const { return m_lb_coupling; }

  /// Restores a checkpoint's clock and forces (marked valid, so that the next
  /// step uses them as an uninterrupted run would).
  void restore(long long steps, double time, std::vector<Vector3d> const &forces);
  bool forces_valid() const { return m_forces_valid; }
  /// Counts the changes of the set-up through this class (particles added,
  /// positions, masses, types, cells, interactions, thermostat, coupling,
  /// fluid, time step; not velocities, external forces or fixed
  /// coordinates); a run leaves it as it is. The Python stability check
  /// compares it instead of the particles' masses and types, which take a
  /// copy each (34 ms at 150,000 particles).
  std::uint64_t set_up_version() const { return m_set_up_version; }

  /// The per-particle conditions of the explicit friction steps (LB coupling,
  /// Langevin), checked when a run starts. @throws StabilityError
  void check_explicit_stability() const;

  /// Recomputes all forces at the current positions and velocities.
  void compute_forces();
  /// How a run shares the particles among the ranks (see Decomposition):
  /// the particles this rank worked on in the last run, and how often they
  /// have been distributed (0 on one rank, which works on all of them).
  int n_held() const;
  long long distributions() const { return m_domain.distributions(); }
  /// Advances the system by @p n time steps; the LB fluid steps every tau/dt.
  /// @throws SimulationError if a force becomes non-finite or cells cross.
  void integrate(long long n);

private:
  int lb_interval() const;
  /// The forces on the particles of the rank's store (work()).
  void force_calc(long long step, bool spread_to_fluid);
  /// The store a run works on: the system's on one rank, the rank's own and
  /// ghost units on several (m_domain).
  Particles &work() { return m_split ? m_domain.particles : m_particles; }
  std::vector<oif::Cell> const &work_cells() const { return m_split ? m_domain.cells : m_cells; }
  /// Before a run or a force calculation: the particles distributed over the
  /// ranks, if they have changed since the last time.
  void distribute();
  /// After one: every rank holds every particle again.
  void collect();
  /// The membrane forces of the store's own cells, added to its forces.
  void add_membrane_forces(Particles &p);
  /// Raises @p error (or the first one of the lowest rank that has one) on
  /// every rank, with the rank that found it. Collective.
  void agree(std::string const &error) const;

  Vector3d m_box_l;
  double m_time_step;
  double m_time = 0.;
  long long m_steps = 0;
  std::shared_ptr<lb::LBFluid> m_lb;
  Particles m_particles;
  std::vector<oif::Cell> m_cells;
  nonbonded::NonBondedInteractions m_nonbonded;
  nonbonded::MembraneContacts m_contacts;
  std::optional<Langevin> m_langevin;
  std::optional<coupling::LBCoupling> m_lb_coupling;
  bool m_forces_valid = false;
  std::uint64_t m_set_up_version = 0;
  /// The forces are out of date, and the set-up is another (set_up_version()).
  void set_up_changed() {
    m_forces_valid = false;
    ++m_set_up_version;
  }
  bool m_split = false; ///< a run of several ranks: work() is m_domain's
  bool m_constraint_forces_summed = true;
  Decomposition m_domain;
  std::vector<int> m_membrane_tasks; ///< add_membrane_forces()'s batches and single cells
};

} // namespace cellflow
