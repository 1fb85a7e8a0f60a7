/// @file D3Q19 lattice-Boltzmann fluid: MRT collision in ESPResSo's mode basis.
///
/// Scheme (identical to ESPResSo 4.x CPU LB without thermalisation):
///  - populations are stored as deviations n_i - w_i rho_0 (better round-off);
///  - shear stress relaxes with gamma_shear = 1 - 2/(6 nu + 1), the bulk mode
///    with gamma_bulk, the nine ghost modes are set to zero. With all ghost
///    modes projected out, the post-collision populations depend on rho, j and
///    the stress Pi only, so the collision is evaluated in moment form
///    (n_i = w_i [rho + 3 c_i.j + 9/2 (Pi - rho/3 I):(c_i c_i - I/3)]), which is
///    the same arithmetic as ESPResSo's mode transform without its 19x19 product;
///  - body forces enter in mode space (Guo): j -> j + f and
///    Pi -> Pi + (1+gamma_s)/2 (u f + f u)_traceless + (1+gamma_b)/3 (u.f) I,
///    with u = (j + f/2)/rho; the equilibrium stress is built from j + f/2;
///  - fluid velocity u = (sum n_i c_i + f/2)/rho (half-step correction);
///  - half-way link bounce-back on boundary nodes, Ladd's term
///    +2 w_i rho_0 (c_i.u_wall)/c_s^2 for moving walls.
///
/// Implementation: one population array in structure-of-arrays layout,
/// streamed in place with the AA pattern (see m_pop): steps alternate between
/// a pull-and-push update and a purely local one, so that every node reads and
/// writes the same 19 slots and no second grid is needed. Ghost slots and
/// bounce-back links are set after each step (refresh_derived_slots()), so the
/// kernel itself has no branch on the geometry.
///
/// Domain decomposition: the lattice is split into blocks over a grid of
/// ranks (communication::Communicator); each rank updates its block, and the
/// ghost layer is exchanged by messages (with oneself, a copy). The geometry
/// (which node is solid) is known on every rank. Node getters answer for the
/// nodes this rank owns (owns()); totals and wall forces are summed over the
/// ranks. Every function that changes the state or reads totals is collective.
/// The particle coupling: the ranks pass the particles they hold (their own
/// and ghosts, see Decomposition; every particle whose stencil touches a
/// rank's block is among them). Each rank builds the stencils of the
/// particles that touch its block,
/// computes the moments of the stencil nodes it owns, interpolates
/// at the positions whose lowest stencil node it owns (with the values of the
/// next blocks' first layers from their owners), and spreads the forces of
/// the particles that touch its block onto its own nodes.
#pragma once

#include "lb/D3Q19.hpp"
#include "lb/LBParameters.hpp"
#include "lb/LatticeBlock.hpp"
#include "utils/Vector.hpp"
#include "utils/aligned_vector.hpp"

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

namespace cellflow::shapes {
class Shape;
}

namespace cellflow::lb {

using Populations = std::array<double, d3q19::Q>;

/// A shape whose nodes are solid for the fluid, optionally moving.
struct LBBoundary {
  std::shared_ptr<shapes::Shape const> shape;
  Vector3d velocity = Vector3d::Zero(); ///< wall velocity (physical units)
  Vector3d force = Vector3d::Zero();    ///< force of the fluid on it during the last step
};

class LBFluid {
public:
  /// @param node_grid ranks along each axis (0: chosen, see communication::rank_grid()).
  /// @throws std::invalid_argument if box_l is not a positive multiple of
  ///         agrid, or the grid of ranks does not fit the ranks or the lattice.
  LBFluid(LBParameters const &params, Vector3d const &box_l,
          Vector3i const &node_grid = Vector3i::Zero());

  LBParameters const &params() const { return m_params; }
  /// Nodes of the whole lattice along each axis.
  Vector3i const &shape() const { return m_shape; }
  /// The coordinates of node @p g of the whole lattice (x fastest).
  Vector3i lattice_node(std::ptrdiff_t g) const {
    auto const nx = static_cast<std::ptrdiff_t>(m_shape[0]),
               ny = static_cast<std::ptrdiff_t>(m_shape[1]);
    return {static_cast<int>(g % nx), static_cast<int>(g / nx % ny),
            static_cast<int>(g / (nx * ny))};
  }
  Vector3d box_l() const { return m_shape.cast<double>() * m_params.agrid; }
  /// Ranks along each axis.
  Vector3i const &rank_grid() const { return m_rank_grid; }
  /// The lattice nodes [first, end) along each axis of rank @p rank's block
  /// (rank = x + gx (y + gy z) in the rank grid).
  std::pair<Vector3i, Vector3i> rank_block(int rank) const {
    Vector3i const g = m_rank_grid;
    Vector3i const at(rank % g[0], rank / g[0] % g[1], rank / (g[0] * g[1]));
    Vector3i first, end;
    for (int a = 0; a < 3; ++a)
      first[a] = block_start(a, at[a]), end[a] = block_start(a, at[a] + 1);
    return {first, end};
  }
  /// Whether this rank holds the node (global indices, folded periodically):
  /// the node getters answer for such nodes only.
  bool owns(Vector3i const &node) const;
  long long steps() const { return m_steps; }

  /// Advance the fluid by one LB time step tau.
  /// @throws SimulationError if a fluid node has NaN or exceeds
  ///         max_lattice_velocity; the step is complete (and counted), so the
  ///         state is the one after it and can be inspected.
  void step();
  /// Advance by @p n steps (the time loop stays in C++).
  void run(long long n);

  // --- uniform force ---------------------------------------------------------
  void set_ext_force_density(Vector3d const &f);

  // --- node access (global node indices, folded periodically) ---------------
  // Getters: nodes this rank owns (owns()). Setters: collective, every rank
  // passes the same values (a node's populations may sit on its neighbours).
  double node_density(Vector3i const &node) const;
  /// Half-step corrected velocity (sum n c + F/2)/rho; the wall velocity on a boundary node.
  Vector3d node_velocity(Vector3i const &node) const;
  /// Pre-collision populations in density units (they sum to the density).
  Populations node_populations(Vector3i const &node) const;
  void set_node_populations(Vector3i const &node, Populations const &pop);
  /// Sets the equilibrium populations of density @p rho and velocity @p u.
  void set_node_density_velocity(Vector3i const &node, double rho, Vector3d const &u);
  bool node_is_boundary(Vector3i const &node) const;
  /// Index of the boundary owning the node, -1 for a fluid node.
  int node_boundary(Vector3i const &node) const;

  /// Adds a force density (physical units) that acts during the next step only
  /// (used by particle coupling); ignored on ranks that do not own the node.
  void add_node_force_density(Vector3i const &node, Vector3d const &f);

  // --- particle coupling (batched) ---------------------------------------------
  // The interface between the fluid and the particles, over whole arrays (as
  // ESPResSo's LB::Solver): a domain-decomposed or GPU fluid implements the
  // same two calls. Each position's stencil is computed once, kept, and reused
  // by the spread_forces() that follows; the moments of a lattice node are
  // computed once however many particles share it.

  /// Fluid velocities at @p pos, each trilinearly interpolated from the 8 nodes
  /// around it: sum_i w_i j_i/rho_i with j = sum n c the momentum density of the
  /// current (pre-collision) populations, plus, when @p half_force, half the
  /// uniform external force density (sum_i w_i f_ext/(2 rho_i)). Boundary nodes
  /// are left out and the weights renormalised over the fluid nodes, so that
  /// velocity and force use the same stencil everywhere (also next to walls).
  /// @param[out] u one velocity per position (physical units).
  /// @param[out] self_coefficient if not null, one per position:
  ///            sum_i w_i^2/(rho_i a^3), the velocity change per unit force and
  ///            time that the particle's own force causes at its position.
  /// @param every_rank true: every rank gets every velocity (from the rank
  ///        that answers for it); false: a rank gets those it answers for
  ///        (answers()), and -0 for the others.
  /// @throws SimulationError if a position is not finite or all 8 nodes around
  ///         it are boundary nodes.
  void interpolate_velocities(std::vector<Vector3d> const &pos, bool half_force,
                              std::vector<Vector3d> &u, std::vector<double> *self_coefficient,
                              bool every_rank = true);
  /// Per position of the last interpolate_velocities(): the rank that
  /// answers for it (exactly one does; rank 0 on one rank).
  std::vector<int> const &answers() const { return m_stencils.owner; }
  /// Spreads forces[k] (forces, not densities) onto the 8 nodes around
  /// position k of the last interpolate_velocities(), with its weights (the
  /// stencils are reused, not built again); they act during the next step.
  /// Each node sums its contributions in the order of the particles, so the
  /// result does not depend on the number of threads.
  /// @throws std::logic_error without stencils (no interpolation since the
  ///         boundaries changed), std::invalid_argument for another count.
  void spread_forces(std::vector<Vector3d> const &forces);

  // --- boundaries -------------------------------------------------------------
  /// @throws std::invalid_argument if the wall moves faster than 0.2 lattice units.
  int add_boundary(std::shared_ptr<shapes::Shape const> shape, Vector3d const &velocity);
  void clear_boundaries();
  std::vector<LBBoundary> const &boundaries() const { return m_boundaries; }

  // --- totals (physical units, fluid nodes only, summed over the ranks) -------
  double total_mass() const;
  /// Sum over fluid nodes of (sum n c + F/2) * agrid^3 (momentum).
  Vector3d total_momentum() const;

  /// Forces the kernel with (true) or without (false) software prefetch, or
  /// leaves the choice to the size of the populations, the force field and
  /// the coupling stencils (std::nullopt, the default). Both give the same
  /// results bit for bit; for tests and benchmarks.
  void set_prefetch(std::optional<bool> prefetch) { m_prefetch = prefetch; }

  // --- checkpoints -------------------------------------------------------------
  /// The complete dynamic state: populations, the pending force field, the
  /// layout and the step count. From raw_state(): this rank's padded block
  /// (ghosts included; one rank only, for checkpoints of format versions
  /// 1-3); from lattice_state(): the whole lattice node by node. Restoring it
  /// into a fluid with the same parameters, box and boundaries continues the
  /// run bit for bit.
  struct RawState {
    std::vector<double> populations, force;
    bool force_active = false;
    bool reversed = true; ///< the layout of the populations, see m_reversed
    long long steps = 0;
  };
  RawState raw_state() const;
  /// @throws std::invalid_argument if the sizes do not match this lattice.
  void set_raw_state(RawState const &state);
  /// Collective: rank 0 gets @p per_node values of every node of the whole
  /// lattice, each from the rank that owns it: fill(node, out) writes them on
  /// the owner, put(g, values) takes them on rank 0 (g: the node's index in
  /// the whole lattice, x fastest). No other rank holds more than its block.
  using NodeFill = std::function<void(Vector3i const &, double *)>;
  using NodePut = std::function<void(std::ptrdiff_t, double const *)>;
  void gather_nodes_to_root(int per_node, NodeFill const &fill, NodePut const &put) const;
  /// The same state in a form that does not depend on the decomposition or
  /// the parity: for every node of the whole lattice (x fastest), the 19
  /// values n_i - w_i rho_0 it collides in the next step (populations
  /// [i * nodes + node]) and the pending force field ([k * nodes + node],
  /// empty if none). Collective; rank 0 gets the whole state, the others
  /// the flags and empty arrays (they hold no more than their block). Restored
  /// by set_lattice_state() on any number of ranks: the run continues bit
  /// for bit (the wall forces, sums over the ranks, to round-off when the
  /// number of ranks differs).
  RawState lattice_state() const;
  /// Collective: rank 0's state is restored on every rank (rank 0 sends
  /// each its block; the others' arrays may be empty, their flags are used).
  /// @throws std::invalid_argument on every rank if the sizes of rank 0's
  ///         arrays do not match.
  void set_lattice_state(RawState const &state);
  /// A lattice state held elsewhere (a checkpoint's arrays), read in place.
  struct LatticeStateView {
    double const *populations = nullptr;
    std::size_t populations_size = 0;
    double const *force = nullptr;
    std::size_t force_size = 0;
    bool force_active = false;
    bool reversed = true;
    long long steps = 0;
  };
  /// set_lattice_state() without a copy of the state.
  void set_lattice_state(LatticeStateView const &state);

  /// Position of a node's centre, (i + 1/2) agrid.
  Vector3d node_position(Vector3i const &node) const;

private:
  /// The kernel (one step of every node); true if a fluid node broke the
  /// limits of check_stability(). Prefetch: software prefetch for lattices
  /// that do not fit in the cache (the same arithmetic, bit for bit).
  template <bool ForceField, bool Prefetch> bool stream_collide();
  /// Reversed state: the periodic images into the ghost slots that are read.
  void fill_ghosts();
  /// After a step from a reversed state: the ghost slots written into their images.
  void fold_ghosts();
  /// Copies layer @p from of this block to layer @p to of the neighbour on
  /// side @p side (+1 or -1) of @p axis, for the arrays k with sign(c_k) ==
  /// @p sign along it, while receiving the same from the other side.
  void transfer_layer(int axis, int side, int sign, int from, int to);
  /// @throws std::invalid_argument on more than one rank (what needs it is not decomposed yet).
  void require_one_rank(char const *what) const;
  /// Solid node: the boundary owning a node, -1 for fluid (any node, any rank).
  int global_boundary(Vector3i const &node) const;
  /// Ghost slots (fill_ghosts, or fold_ghosts @p after_step) and bounce-back links.
  void refresh_derived_slots(bool after_step);
  /// Calls f(index in the whole lattice, local index) for every node of this
  /// rank's block.
  template <typename F> void for_each_owned_node(F &&f) const {
    Vector3i const &n = m_block.n, &o = m_block.offset;
    for (int z = 0; z < n[2]; ++z)
      for (int y = 0; y < n[1]; ++y)
        for (int x = 0; x < n[0]; ++x)
          f(o[0] + x +
                static_cast<std::ptrdiff_t>(m_shape[0]) *
                    (o[1] + y + static_cast<std::ptrdiff_t>(m_shape[1]) * (o[2] + z)),
            m_block.interior_index({x, y, z}));
  }
  /// f(g) for the nodes of rank @p rank's block, g their index in the whole
  /// lattice, in the order of for_each_owned_node() on that rank.
  template <typename F> void for_each_node_of_block(int rank, F &&f) const;
  void apply_boundary_links();
  void allocate_force_field();
  void rebuild_boundaries();
  void check_stability() const;
  /// Padded index of an owned node (or of a node in the ghost layer).
  std::ptrdiff_t local_index(Vector3i const &node) const;
  /// local_index() of an owned node. @throws std::invalid_argument for another.
  std::ptrdiff_t owned_index(Vector3i const &node) const;
  /// Index in m_pop of population i of the node at padded index @p idx (the
  /// value it collides in the next step).
  std::ptrdiff_t slot(int i, std::ptrdiff_t idx) const;
  Populations gather(std::ptrdiff_t idx) const;
  /// Density and momentum density sum n c of the pre-collision populations (lattice units).
  std::pair<double, Vector3d> moments(std::ptrdiff_t idx) const;
  Vector3d node_force_lu(std::ptrdiff_t idx) const;
  bool is_fluid(std::ptrdiff_t idx) const { return m_mask[idx] != 0.; }

  /// The coupling stencils of one set of positions: particle p touches lattice
  /// node index[8p + k] (in the whole lattice, x fastest) with weight[8p + k]
  /// (renormalised over the fluid nodes, 0 for a boundary node). The fluid
  /// nodes touched are numbered by slot, from 1 on: slot[8p + k] (0 for a
  /// boundary node), node[s] its lattice index, local[s] its padded index on
  /// this rank (-1: another rank's, and for slot 0). A full numbering gives the
  /// slots in the order the particles first touch their nodes; nodes touched
  /// later are appended, nodes no longer touched keep theirs (see
  /// build_stencils()).
  struct Stencils {
    bool valid = false;         ///< index and weight are those of the last positions
    bool valid_nodes = false;   ///< slot, node, local and by_node are those of index
    std::ptrdiff_t changed = 0; ///< entries changed since the last full numbering
    std::vector<std::int32_t> index;
    std::vector<double> weight;
    std::vector<int> slot;
    std::vector<std::int32_t> node, local;
    /// The slots in the order of their nodes in this rank's block (slots
    /// appended since the last full numbering at the end), for the passes
    /// that read or write the lattice. Its first first_local entries are
    /// slot 0 and the nodes of other ranks (until the next full numbering).
    std::vector<int> by_node;
    int first_local = 0;
    /// The positions in by_node (from first_local on) where a run of slots
    /// begins whose nodes lie within eight padded indices of the run's first
    /// one (a node of another rank, appended since the last full numbering,
    /// is a run of its own): one vector load of each population array
    /// serves the whole run.
    std::vector<int> runs;
    /// Per particle: the rank that answers for it (the owner of the
    /// particle's lowest stencil node index[8p]).
    std::vector<int> owner;
    /// Per particle: 1 if any of its 8 nodes is in this rank's block (it
    /// spreads forces here).
    std::vector<char> touches;
    /// The slots whose nodes this rank owns in the first layer of its block
    /// along a split axis, in slot order (face_owner()): it sends their
    /// values to the others (empty on one rank). The stencils of the other
    /// ranks' particles reach this rank's nodes only there.
    std::vector<int> face;
  };
  /// Builds m_stencils for @p pos. @throws SimulationError as interpolate_velocities().
  void build_stencils(std::vector<Vector3d> const &pos);
  /// Numbers the fluid nodes of m_stencils.index anew (slot, node, local, by_node).
  void number_stencil_nodes();
  /// Moves the entries whose node changed (m_new_index) to the slots of their
  /// new nodes, appending slots for nodes not numbered yet.
  void update_stencil_nodes();
  /// The padded index on this rank of lattice node @p node (x fastest), or -1.
  std::int32_t stencil_local_index(std::int32_t node) const;

  /// The first node along axis @p a of the blocks at rank coordinate @p r
  /// (0 .. m_rank_grid[a]; the last gives the number of nodes).
  int block_start(int a, int r) const {
    return static_cast<int>(static_cast<long long>(m_shape[a]) * r / m_rank_grid[a]);
  }
  /// The rank that owns lattice node @p node if the node is in the first
  /// layer of that rank's block along an axis split over ranks, -1 otherwise:
  /// the nodes a stencil reaches beyond its lowest node's block (see Stencils).
  int face_owner(std::int32_t node) const;

  /// A bounce-back link: the fluid node pulls direction dir from a solid node
  /// (or its ghost image), see apply_boundary_links().
  struct Link {
    std::ptrdiff_t node_slot;   ///< slot dir of the fluid node (index in m_pop)
    std::ptrdiff_t source_slot; ///< slot opp(dir) of the solid or ghost source
    int dir;
    int boundary;
    double wall_term; ///< 6 w_i rho_0 c_i.u_wall (lattice units)
  };

  LBParameters m_params;
  Vector3i m_shape = Vector3i::Zero();     ///< nodes of the whole lattice
  Vector3i m_rank_grid = Vector3i::Ones(); ///< ranks along each axis
  /// ranks of the neighbouring blocks, [axis][0: the -1 side, 1: the +1 side]
  std::array<std::array<int, 2>, 3> m_neighbour{};
  LatticeBlock m_block;
  std::array<std::ptrdiff_t, d3q19::Q> m_shift{};
  /// The populations, [Q][padded size], one array streamed in place (the AA
  /// pattern of Bailey et al. 2009). Two layouts alternate step by step:
  ///  - reversed (m_reversed, the start): every node keeps its post-collision
  ///    f_i in its own slot opp(i); population n_i of node y (the value it
  ///    collides next) is slot opp(i) of its upstream neighbour y - c_i;
  ///  - natural: n_i of node y is its own slot i.
  /// A step from a reversed state pulls and pushes (neighbour slots), a step
  /// from a natural state reads and writes its own slots only; slot() hides
  /// the difference from everything outside the kernel.
  aligned_vector<double> m_pop;
  bool m_reversed = true;
  std::optional<bool> m_prefetch; ///< see set_prefetch()
  /// [3][padded size] extra force, lattice units; allocated by the first
  /// force added (a fluid without particles does without it).
  aligned_vector<double> m_force;
  bool m_force_active = false;
  aligned_vector<double> m_mask;        ///< 1 for fluid nodes, 0 for solid and ghost (padded index)
  std::vector<std::int16_t> m_boundary; ///< owning boundary per node, -1 for fluid
  /// owning boundary of every node of the whole lattice (x fastest), -1 for fluid
  std::vector<std::int16_t> m_global_boundary;
  /// the same as bits, 1 for a fluid node (node g is bit g % 64 of word g / 64):
  /// small enough to stay in the cache while the coupling stencils are built
  std::vector<std::uint64_t> m_global_fluid;
  /// the same bits for the coupling stencils, by their lowest node: 1 where
  /// all 8 nodes of the stencil are fluid (periodic), which spares 8 lookups
  std::vector<std::uint64_t> m_fluid_stencil;
  static bool is_fluid_bit(std::uint64_t const *bits, std::int32_t node) {
    return (bits[node >> 6] >> (node & 63)) & 1;
  }
  std::vector<double> m_halo_send, m_halo_recv; ///< transfer_layer() buffers
  std::vector<LBBoundary> m_boundaries;
  std::vector<Link> m_links;
  std::vector<double> m_link_sums; ///< per boundary and direction, reused every step
  Stencils m_stencils;
  /// per axis and lattice coordinate: the rank coordinate of the block that
  /// holds it, and 1 where that is this rank's block
  std::array<std::vector<int>, 3> m_rank_coord;
  std::array<std::vector<char>, 3> m_in_block;
  std::vector<int>
      m_node_slot; ///< per node of the lattice, its stencil slot or -1 (allocated lazily)
  std::vector<std::int32_t> m_new_index; ///< stencil nodes being built, compared with the last
  std::vector<double> m_stencil_total;   ///< per particle: fluid weight before renormalising
  /// per slot: velocity (physical units) and 1/density (lattice units)
  aligned_vector<double> m_slot_values;
  std::vector<double> m_face_send; ///< per face slot (Stencils::face): its 4 values and node
  aligned_vector<double> m_slot_f; ///< per slot: the sum of its spread force densities, and 0
  Vector3d m_ext_force_lu = Vector3d::Zero();
  double m_gamma_shear = 0., m_gamma_bulk = 0., m_rho0_lu = 0.;
  long long m_steps = 0;
};

} // namespace cellflow::lb
