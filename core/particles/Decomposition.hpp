/// @file The particles each rank works on during a run on several ranks.
///
/// Outside a run every rank holds every particle, so that getters, setters,
/// checkpoints and writers see the same arrays everywhere. During a run
/// (System::integrate()) a rank works on a store of its own: the units it
/// owns, and ghost copies of the other ranks' particles that can act on its
/// own or on its lattice nodes before the particles are distributed again.
/// A unit is a cell (all its nodes: every membrane term of a cell stays on
/// one rank) or a free particle; a rank owns the cells whose centroid lies
/// in its block, and the free particles in it, when the particles are
/// distributed. It holds whole the units within reach of its own (pair
/// forces and membrane contacts need them whole), and of the others the
/// particles within the halo of its block (their stencils may reach its
/// lattice nodes).
///
/// A ghost moves as the original does: it gets its force from the owner
/// (membrane, repulsions, thermostat) and its coupling force from the rank
/// that answers for it in the fluid, and is integrated with the same
/// operations, bit for bit. The store keeps the particles in increasing id,
/// so that every sum over them (a particle's Verlet partners, a lattice
/// node's stencil contributions, a node's membrane contacts) adds what one
/// rank adds, in the same order.
///
/// The particles are distributed again when one has moved by more than half
/// the margin along an axis since the last time: until then every unit that
/// can come within the reach of an own unit, and every particle that can
/// come within the halo of this rank's block, is held here. On one rank
/// nothing of this is used: the system's store is the rank's store.
#pragma once

#include "oif/CellType.hpp"
#include "particles/Particles.hpp"
#include "utils/Vector.hpp"

#include <vector>

namespace cellflow {

class Decomposition {
public:
  /// A rank's part of the box: [lo, hi) along each axis (its lattice block).
  struct Block {
    Vector3d lo, hi;
  };

  /// Builds this rank's store from @p all (the same on every rank).
  /// @param blocks one per rank
  /// @param reach the farthest two particles act on each other (pair
  ///        interactions, membrane contacts)
  /// @param halo the farthest a particle acts on a block's lattice nodes
  ///        (its coupling stencil; 0 without coupling)
  /// @param margin how far the particles may move before they are
  ///        distributed again (> 0)
  void distribute(Particles const &all, std::vector<oif::Cell> const &cells,
                  std::vector<Block> const &blocks, Vector3d const &box, double reach, double halo,
                  double margin);
  /// Whether the store is that of the system's particles as they are.
  bool distributed() const { return m_distributed; }
  /// The system's particles or cells changed: distribute them again.
  void forget() { m_distributed = false; }
  /// How often the particles have been distributed so far.
  long long distributions() const { return m_distributions; }
  /// Whether every rank holds every particle (a system smaller than the
  /// ghost layers): then the stores are the same on every rank.
  bool everywhere() const { return m_everywhere; }

  /// The store: p.id holds the particles' ids, p.cell their cells' ids.
  Particles particles;
  /// The cells of the store (first_particle: their first in the store).
  std::vector<oif::Cell> cells;
  std::vector<char> own_cell; ///< per cell of the store: this rank owns it
  std::vector<int> owner;     ///< per particle of the store: the rank that owns it
  std::vector<char> own;      ///< per particle of the store: this rank owns it

  /// Whether a particle of the store has moved by more than half the margin
  /// along an axis since distribute() (or is not finite). Not collective.
  bool moved_too_far() const;
  /// Gives every holder of an item the value of the rank that owns it:
  /// item k, data[k], belongs to particle particle[k] of the store (k if
  /// null) and is owned by rank item_owner[k], which must hold it. Point to
  /// point with the ranks that hold units this rank holds.
  void share(Vector3d *data, int n, int const *item_owner, int const *particle) const;
  /// Writes the positions, velocities and forces of this rank's own
  /// particles into @p all, and gives every rank those of the others: then
  /// @p all holds the run's state on every rank. Collective.
  void collect(Particles &all) const;

private:
  bool m_distributed = false;
  bool m_everywhere = false;
  long long m_distributions = 0;
  double m_margin = 0.;
  std::vector<Vector3d> m_at;    ///< the store's positions when distributed
  std::vector<int> m_owner_of;   ///< per particle of the system: its owner
  std::vector<int> m_holders_at; ///< per particle of the store: its holders, from here
  std::vector<int> m_holders;    ///< the ranks holding each particle (CSR of m_holders_at)
  std::vector<int> m_peers;      ///< the other ranks that hold a unit this one holds
  std::vector<int> m_peer_of;    ///< per rank: its index in m_peers, or -1
  mutable std::vector<std::vector<double>> m_send, m_recv;
  mutable std::vector<int> m_cursor;
};

} // namespace cellflow
