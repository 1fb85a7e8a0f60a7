/// @file Short-range repulsion: particle pairs by type and particles against
/// constraint shapes (walls, tubes, obstacles).
///
/// Pairs come from a Verlet list: every pair closer than the interaction range
/// plus a skin, found with an O(N) cell list, and rebuilt only when a particle
/// has moved more than half the skin since (or the particles or interactions
/// changed). It holds each pair twice, once per partner, so that every
/// particle sums its own forces: threads never write to the same particle, and
/// the sums do not depend on the number of threads.
///
/// Nodes of the same cell never interact here (their membrane forces keep them
/// apart); nodes of different cells, and free particles, do. A pair closer than
/// the offset, or a particle on the solid side of a constraint, stops the run
/// with a SimulationError instead of letting the cells cross silently.
#pragma once

#include "nonbonded_interactions/SoftSphere.hpp"
#include "particles/Particles.hpp"
#include "utils/Vector.hpp"

#include <array>
#include <map>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

namespace cellflow::shapes {
class Shape;
}
namespace cellflow::communication {
class Communicator;
}

namespace cellflow::nonbonded {

struct Constraint {
  std::shared_ptr<shapes::Shape const> shape;
  int particle_type; ///< the type whose pair interaction with a node applies
};

class NonBondedInteractions {
public:
  /// Sets (or replaces) the soft-sphere interaction between two particle types.
  void set_soft_sphere(int type1, int type2, SoftSphere const &ia);
  void remove(int type1, int type2);
  /// Verlet skin (length); negative selects the default, a quarter of the
  /// largest interaction range. @throws std::invalid_argument if not finite.
  void set_skin(double skin);
  /// The skin in use (0 without pair interactions).
  double skin() const;
  /// Forgets the pair list (particles added, moved by hand, retyped).
  void invalidate_pairs() { m_pairs_valid = false; }
  /// Number of times the pair list was built (for tests and benchmarks).
  long long pair_list_builds() const { return m_builds; }
  std::optional<SoftSphere> soft_sphere(int type1, int type2) const;
  std::map<std::pair<int, int>, SoftSphere> const &pairs() const { return m_pairs; }

  int add_constraint(std::shared_ptr<shapes::Shape const> shape, int particle_type);
  std::vector<Constraint> const &constraints() const { return m_constraints; }
  /// Total force each constraint received from the particles in the last step.
  std::vector<Vector3d> const &constraint_forces() const { return m_constraint_forces; }

  /// Adds the repulsive forces to p.force; positions are folded into @p box.
  /// Only the particles with @p only set (all if null) get theirs and add
  /// to constraint_forces() (a rank's own particles; the others are partners).
  /// @throws SimulationError on overlap or wall penetration.
  void add_forces(Particles &p, Vector3d const &box, char const *only = nullptr);
  /// Sums constraint_forces() over the ranks (each added its own particles').
  void sum_constraint_forces(communication::Communicator const &comm);
  double energy(Particles const &p, Vector3d const &box) const;
  /// Largest centre distance over all pair interactions (0 without any).
  double max_pair_range() const;

private:
  static std::pair<int, int> key(int t1, int t2) { return std::minmax(t1, t2); }
  SoftSphere const *find(int t1, int t2) const;
  /// Calls f(i, j, d) for every particle pair closer than @p range, with d the
  /// minimum-image vector from j to i.
  template <typename F>
  void for_each_pair(Particles const &p, Vector3d const &box, double range, F f) const;
  /// Calls f(k, i, ia, d, normal) for every particle i (with @p only set, if
  /// not null) within range of constraint k.
  template <typename F>
  void for_each_wall_contact(Particles const &p, Vector3d const &box, char const *only, F f) const;

  /// Dense [type1 * n + type2] table of the interactions for the types of @p p
  /// and of the constraints.
  void update_type_table(Particles const &p) const;
  SoftSphere const *table(int t1, int t2) const { return m_table[t1 * m_table_types + t2]; }
  void build_pair_list(Particles const &p, Vector3d const &box);
  bool pair_list_is_current(Particles const &p) const;

  std::map<std::pair<int, int>, SoftSphere> m_pairs;
  std::vector<Constraint> m_constraints;
  std::vector<Vector3d> m_constraint_forces;
  double m_skin = -1.;
  // the Verlet list: partners of particle i are m_partners[m_first[i] .. m_first[i + 1])
  bool m_pairs_valid = false;
  long long m_builds = 0;
  std::vector<int> m_first, m_partners;
  std::vector<Vector3d> m_built_at; ///< positions when the list was built
  double m_built_skin = 0.;
  mutable std::vector<SoftSphere const *> m_table;
  mutable int m_table_types = 0;
  // cell-list buffers reused every step
  mutable std::vector<int> m_cell_start, m_cell_particles, m_cell_fill;
  mutable std::vector<std::array<int, 3>> m_cell_coords;
};

} // namespace cellflow::nonbonded
