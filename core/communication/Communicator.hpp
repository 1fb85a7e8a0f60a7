/// @file The ranks of a run and the few collective operations the core needs.
///
/// SPMD, as in LAMMPS or HOOMD-blue: every rank runs the same script. A
/// process started by mpiexec joins MPI_COMM_WORLD; one started without it is
/// a run of one rank and never initialises MPI, so that a serial run pays
/// nothing for it. Either way the core calls the same functions: with one rank
/// they are copies. MPI's header stays in Communicator.cpp.
#pragma once

#include "utils/Vector.hpp"

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

namespace cellflow::communication {

class Communicator {
public:
  /// The ranks of this run (initialises MPI on first use under mpiexec).
  static Communicator const &world();
  /// A run of this rank alone (rank 0 of 1): its operations are copies. For
  /// code that is collective on world() but must work on this rank's data
  /// only (the membrane contacts of a rank's own and ghost cells).
  static Communicator const &self();

  int rank() const { return m_rank; }
  int size() const { return m_size; }

  /// Element-wise sum over the ranks, in place, on every rank.
  void sum(double *data, std::size_t n) const;
  /// True on every rank if @p local is true on any.
  bool any(bool local) const;
  /// The smallest value over the ranks, on every rank.
  int min(int local) const;
  /// Gives every rank every item from the rank that owns it: data[i] is
  /// overwritten with rank owner[i]'s (every rank passes the same owners).
  /// The owner's values bit for bit, by one all-gather of the owned items:
  /// on 2 ranks a quarter of the time of a sum of the whole array (0.09
  /// against 0.4 ms for 900 kB here), and no pass that fills the others'
  /// items with -0 for such a sum. The items move as runs of one owner, and
  /// not at all when each rank's are one run, in rank order (the membrane
  /// forces of cells split over the ranks by id).
  void share_owned(Vector3d *data, std::size_t items, int const *owner) const;
  /// The ranks' arrays joined in rank order, on every rank.
  std::vector<double> concatenate(std::vector<double> const &local) const;
  /// The same on rank 0 only (empty on the others), which alone needs the
  /// memory for all of them.
  std::vector<double> gather_to_root(std::vector<double> const &local) const;
  /// This rank's part [begin, end) of @p n items cut into contiguous parts of
  /// (nearly) equal size, in rank order.
  std::pair<int, int> share(int n) const {
    auto const at = [&](int r) { return static_cast<int>(static_cast<long long>(n) * r / m_size); };
    return {at(m_rank), at(m_rank + 1)};
  }
  /// Rank @p root's string, on every rank.
  std::string broadcast(std::string const &value, int root) const;
  /// Sends @p n doubles to rank @p dest while receiving @p n from rank
  /// @p source (to oneself: a copy). All ranks call it together.
  void exchange(double const *send, int dest, double *recv, int source, std::size_t n) const;
  /// Sends @p n doubles to rank @p dest, which receive()s them.
  void send(double const *data, std::size_t n, int dest) const;
  /// Receives the @p n doubles that rank @p source send()s.
  void receive(double *data, std::size_t n, int source) const;
  /// Point to point with a few ranks at once: sends send[k] to rank
  /// peers[k] and receives recv[k] (sized by the caller) from it. The ranks
  /// that exchange list each other; the others are not involved.
  void exchange_with(std::vector<int> const &peers, std::vector<std::vector<double>> const &send,
                     std::vector<std::vector<double>> &recv) const;
  /// Ends every rank of the run (MPI_Abort); with one rank, std::exit.
  [[noreturn]] void abort(int code) const;

private:
  Communicator();
  Communicator(int rank, int size) : m_rank(rank), m_size(size) {}
  int m_rank = 0, m_size = 1;
};

/// A grid of ranks over the three axes for @p ranks ranks: the axes given
/// (non-zero) in @p fixed are kept, the others chosen as MPI_Dims_create does
/// (as equal as possible), the larger factors along z first.
/// @throws std::invalid_argument if the fixed axes do not divide @p ranks.
Vector3i rank_grid(int ranks, Vector3i const &fixed);

} // namespace cellflow::communication
