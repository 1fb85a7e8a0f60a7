/// @file Membrane contact: the membranes of two cells repel each other, at any
/// mesh resolution.
///
/// A node-node repulsion lets two membranes pass through each other wherever
/// its cutoff is shorter than the distance between nodes: a node slips
/// between the nodes of the other cell. Two triangle meshes come near each
/// other in two ways only (as in cloth collision handling, Bridson, Fedkiw &
/// Anderson 2002): a node near a triangle, and an edge near an edge. Both are
/// repelled here, with the soft-sphere law V(d) = a (d - offset)^-n for
/// 0 < d - offset < cutoff, d the distance between the nearest points P and
/// Q of the two pieces:
/// - every node against the nearest point of each other cell's surface (only
///   the nearest triangle of that cell acts, so a node facing an edge or a
///   corner is not repelled twice);
/// - every edge against every edge of another cell whose nearest points lie
///   inside both edges (nearest points at an end are the node case).
/// Each force acts along P - Q and is shared among the nodes of each piece by
/// the weights that make P and Q (barycentric, or along the edge), so
/// momentum and angular momentum are conserved, and it is the gradient of V.
///
/// A node whose nearest point on the other membrane lies inside a triangle,
/// on the triangle's inner side (it has crossed that membrane), or two
/// pieces closer than the offset, stop the run with a SimulationError:
/// cells never cross silently.
#pragma once

#include "communication/Communicator.hpp"
#include "nonbonded_interactions/SoftSphere.hpp"
#include "oif/CellType.hpp"
#include "particles/Particles.hpp"
#include "utils/Vector.hpp"

#include <array>
#include <map>
#include <optional>
#include <utility>
#include <vector>

namespace cellflow::nonbonded {

class MembraneContacts {
public:
  /// Sets (or replaces) the contact between the nodes of type1 and the
  /// membranes of type2 cells, and the other way round.
  void set(int type1, int type2, SoftSphere const &ia);
  std::optional<SoftSphere> get(int type1, int type2) const;
  std::map<std::pair<int, int>, SoftSphere> const &pairs() const { return m_pairs; }
  /// Largest distance with a non-zero force (0 without any contact).
  double max_range() const;
  /// Verlet skin (length); negative selects the default, a quarter of the range.
  void set_skin(double skin);
  double skin() const { return m_skin >= 0. ? m_skin : 0.25 * max_range(); }
  /// The cells changed (added, removed, or given another type): find the
  /// candidates again at the next step.
  void invalidate() { m_valid = false; }
  /// How often the candidates have been searched so far.
  long long searches() const { return m_searches; }

  /// Adds the contact forces to p.force. Collective over @p comm, whose
  /// ranks hold the same particles and share the work: world() outside a
  /// run; Communicator::self() for the particles a rank holds in a run,
  /// with @p own_cells (per cell, if not null) the cells it owns: pairs of
  /// two other cells are left out (their forces are their owners').
  /// @throws SimulationError when a node has crossed another cell's membrane.
  void add_forces(Particles &p, std::vector<oif::Cell> const &cells, Vector3d const &box,
                  communication::Communicator const &comm = communication::Communicator::world(),
                  std::vector<char> const *own_cells = nullptr);
  /// The contact energy. Collective over @p comm, as add_forces().
  double
  energy(Particles const &p, std::vector<oif::Cell> const &cells, Vector3d const &box,
         communication::Communicator const &comm = communication::Communicator::world()) const;

private:
  /// One repelled pair of pieces: the force F(d) (P - Q)/|P - Q| goes to
  /// node[k] with weight w[k] (positive on P's side, negative on Q's).
  struct Contact {
    std::array<int, 4> node;
    std::array<double, 4> w;
    Vector3d direction;
    double d; ///< |P - Q| - offset
    SoftSphere const *ia;
    int pair; ///< the pair of cells (m_cell_pairs), which gives ia on every rank
  };
  /// Cells A (`cell`) and B (`other`) whose pieces may meet, B shifted by
  /// @p shift to its image nearest to A, and their interaction.
  struct CellPair {
    int cell, other;
    Vector3d shift;
    SoftSphere const *ia;
  };
  /// A node of cell A and the triangles of cell B that may come within range
  /// of it: m_near_triangles[begin .. end), in B's triangle order; `pair`
  /// indexes m_cell_pairs.
  struct NodeCandidates {
    int node, begin, end, pair;
  };
  /// An edge of cell A and one of cell B (A < B) that may come within range
  /// (20 bytes: the narrow phase reads them all every step).
  struct EdgeCandidate {
    std::array<int, 2> a, b;
    int pair;
  };
  /// Every contact within range, in a fixed order that does not depend on
  /// when the candidates were found: by pair of cells (A, B), A's nodes
  /// against B's triangles in node order; then, for A < B, A's edges against
  /// B's edges, by pair of cells and in edge order. With several ranks each
  /// evaluates a contiguous share of the candidates, and the shares are
  /// joined in rank order: the same list on every rank as on one. A
  /// collective call.
  std::vector<Contact> const &contacts(Particles const &p, std::vector<oif::Cell> const &cells,
                                       Vector3d const &box) const;
  /// Appends to m_contacts, in the order of k, what eval(k, out, report)
  /// appends to out for k in [begin, end), evaluated on the threads. eval
  /// returns false for a crossing; then the first such k is evaluated again,
  /// with report set, which throws: on every rank, with the message of the
  /// rank of the first crossing (the first one of a single rank).
  template <typename Eval> void collect(int begin, int end, Eval const &eval) const;
  /// Replaces m_contacts[from, end) by the contacts of all ranks from there
  /// on, joined in rank order.
  void join_ranks(std::size_t from) const;
  /// Whether the candidates still hold: the particles and cells are the
  /// same, and no two cells have moved relative to each other by more than
  /// their allowance (the skin, or more for cells further apart) since the
  /// candidates were found.
  bool candidates_are_current(Particles const &p, std::vector<oif::Cell> const &cells) const;
  /// The pieces that can come within range while the list holds (those
  /// within range + skin). Cells whose bounding boxes, grown by the range, the
  /// longest edge and twice the skin, do not overlap are skipped.
  void find_candidates(Particles const &p, std::vector<oif::Cell> const &cells,
                       Vector3d const &box) const;

  std::map<std::pair<int, int>, SoftSphere> m_pairs;
  double m_skin = -1.;
  /// The ranks of the current add_forces() or energy() call, and of the candidates.
  mutable communication::Communicator const *m_comm = nullptr;
  /// Sets m_comm and m_own; a change of either forgets the candidates.
  void use(communication::Communicator const &comm, std::vector<char> const *own_cells) const;
  mutable std::vector<char> m_own; ///< per cell: owned here (empty: all)
  // the Verlet list: candidates, and the positions and skin they were found for
  mutable bool m_valid = false;
  mutable std::vector<CellPair> m_cell_pairs;
  mutable std::vector<NodeCandidates> m_node_candidates;
  mutable std::vector<std::array<int, 3>> m_near_triangles;
  mutable std::vector<EdgeCandidate> m_edge_candidates;
  mutable std::vector<Vector3d> m_built_at;
  mutable std::vector<int> m_built_cells; ///< first particle of each cell
  mutable double m_built_skin = 0.;
  mutable long long m_searches = 0;
  /// per pair of cells (A < B, A * n + B): the relative motion the list allows
  mutable std::vector<double> m_allowance;
  mutable std::vector<Vector3d> m_drift; ///< per cell: mean displacement since the search
  mutable std::vector<double> m_spread;  ///< per cell: largest node deviation from it
  // buffers reused every step
  mutable std::vector<Contact> m_contacts;
  /// The candidates of one cell A (the triangles' begin and end counted in
  /// near_triangles), before they are joined.
  struct Found {
    std::vector<CellPair> pairs; ///< (`pair` of the candidates counted here)
    std::vector<NodeCandidates> nodes;
    std::vector<std::array<int, 3>> near_triangles;
    std::vector<EdgeCandidate> edges;
  };
  /// One thread's buffers of the search.
  struct Scratch {
    std::vector<std::array<int, 3>> triangles; ///< of the other cell near this one
    std::vector<std::array<int, 2>> edges;     ///< of the other cell near this one
    std::vector<Vector3d> centres;             ///< of those triangles or edges
    std::vector<double> radii;                 ///< their centroid-corner or half lengths
    std::vector<int> found;                    ///< candidates of one piece
  };
  /// With several ranks each searches the cells A in [begin, end): gives
  /// every rank the m_found of all cells, in cell order. @p ia_of(A, B) is the
  /// interaction of a pair of cells.
  template <typename IaOf> void share_search(int begin, int end, IaOf const &ia_of) const;
  /// This rank's cells A [begin, end) in a candidate search (see the .cpp).
  std::pair<int, int> search_share(int n_cells) const;
  mutable std::vector<Found> m_found;                        ///< per cell
  mutable std::vector<double> m_search_seconds;              ///< per cell, of its last search
  mutable std::vector<Scratch> m_scratch;                    ///< per thread
  mutable std::vector<std::vector<Contact>> m_part_contacts; ///< per thread
};

} // namespace cellflow::nonbonded
