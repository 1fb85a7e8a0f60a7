#include "communication/Communicator.hpp"

#include <mpi.h>

#include <algorithm>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace cellflow::communication {

namespace {

/// Whether this process was started by a process manager (mpiexec).
bool started_by_mpiexec() {
  for (char const *name : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
    if (std::getenv(name))
      return true;
  return false;
}

bool mpi_active() {
  int initialized = 0, finalized = 0;
  MPI_Initialized(&initialized);
  MPI_Finalized(&finalized);
  return initialized && !finalized;
}

void finalize() {
  if (mpi_active())
    MPI_Finalize();
}

} // namespace

Communicator::Communicator() {
  int initialized = 0;
  MPI_Initialized(&initialized);
  if (!initialized && !started_by_mpiexec())
    return; // one rank, no MPI
  if (!initialized) {
    // OpenMP threads never call MPI, but the Python thread that calls the
    // core need not be the one that started it (the GIL is released in runs)
    int provided = 0;
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_SERIALIZED, &provided);
    if (provided < MPI_THREAD_SERIALIZED)
      throw std::runtime_error("MPI: this MPI library does not provide MPI_THREAD_SERIALIZED");
    std::atexit(finalize);
  }
  MPI_Comm_rank(MPI_COMM_WORLD, &m_rank);
  MPI_Comm_size(MPI_COMM_WORLD, &m_size);
}

Communicator const &Communicator::world() {
  static Communicator const instance;
  return instance;
}

Communicator const &Communicator::self() {
  static Communicator const instance(0, 1);
  return instance;
}

void Communicator::sum(double *data, std::size_t n) const {
  if (m_size == 1)
    return;
  constexpr std::size_t most = 1u << 30; // MPI counts are ints
  for (std::size_t first = 0; first < n; first += most)
    MPI_Allreduce(MPI_IN_PLACE, data + first, static_cast<int>(std::min(most, n - first)),
                  MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
}

bool Communicator::any(bool local) const {
  int value = local ? 1 : 0;
  if (m_size > 1)
    MPI_Allreduce(MPI_IN_PLACE, &value, 1, MPI_INT, MPI_LOR, MPI_COMM_WORLD);
  return value != 0;
}

int Communicator::min(int local) const {
  if (m_size > 1)
    MPI_Allreduce(MPI_IN_PLACE, &local, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
  return local;
}

namespace {

/// Every rank's count and offset for joining @p count doubles of each rank in
/// rank order. The counts are exchanged as 64-bit integers, so that every
/// rank sees a total too large for MPI's int counts and throws (none waits
/// for the others).
std::pair<std::vector<int>, std::vector<int>> join_counts(std::size_t count, int ranks,
                                                          char const *caller) {
  std::vector<long long> counts(static_cast<std::size_t>(ranks));
  long long const local = static_cast<long long>(count);
  MPI_Allgather(&local, 1, MPI_LONG_LONG, counts.data(), 1, MPI_LONG_LONG, MPI_COMM_WORLD);
  long long total = 0;
  for (long long c : counts)
    total += c;
  if (total > std::numeric_limits<int>::max())
    throw std::length_error(std::string(caller) + ": more doubles than MPI counts hold");
  std::vector<int> sizes(counts.begin(), counts.end()), offsets(counts.size(), 0);
  for (int r = 1; r < ranks; ++r)
    offsets[r] = offsets[r - 1] + sizes[r - 1];
  return {sizes, offsets};
}

} // namespace

void Communicator::share_owned(Vector3d *data, std::size_t items, int const *owner) const {
  if (m_size == 1 || items == 0) // (every rank has the same items)
    return;
  if (3 * items > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    throw std::length_error("Communicator::share_owned: more doubles than MPI counts hold");
  // The items come in runs of one owner (a cell's particles, as a rule),
  // packed, received and placed as whole runs. Kept from call to call: an
  // array of this size, allocated every time, is mapped and faulted in
  // every time.
  struct Run {
    std::size_t first, count;
    int owner;
  };
  static thread_local std::vector<Run> runs;
  static thread_local std::vector<int> sizes, offsets, cursor;
  static thread_local std::vector<double> all;
  runs.clear();
  sizes.assign(static_cast<std::size_t>(m_size), 0);
  bool ascending = true; // one run per rank at most, in rank order
  for (std::size_t i = 0; i < items;) {
    int const q = owner[i];
    std::size_t j = i + 1;
    while (j < items && owner[j] == q)
      ++j;
    ascending = ascending && (runs.empty() || runs.back().owner < q);
    runs.push_back({i, j - i, q});
    sizes[q] += static_cast<int>(3 * (j - i));
    i = j;
  }
  offsets.assign(static_cast<std::size_t>(m_size), 0);
  for (int r = 1; r < m_size; ++r)
    offsets[r] = offsets[r - 1] + sizes[r - 1];
  if (ascending) { // the items are already where the all-gather puts them
    MPI_Allgatherv(MPI_IN_PLACE, 0, MPI_DATATYPE_NULL, data->data(), sizes.data(), offsets.data(),
                   MPI_DOUBLE, MPI_COMM_WORLD);
    return;
  }
  all.resize(3 * items);
  double *mine = all.data() + offsets[m_rank]; // packed in place, in item order
  for (Run const &run : runs)
    if (run.owner == m_rank) {
      std::copy_n(data[run.first].data(), 3 * run.count, mine);
      mine += 3 * run.count;
    }
  MPI_Allgatherv(MPI_IN_PLACE, 0, MPI_DATATYPE_NULL, all.data(), sizes.data(), offsets.data(),
                 MPI_DOUBLE, MPI_COMM_WORLD);
  cursor = offsets;
  for (Run const &run : runs) {
    if (run.owner != m_rank)
      std::copy_n(all.data() + cursor[run.owner], 3 * run.count, data[run.first].data());
    cursor[run.owner] += static_cast<int>(3 * run.count);
  }
}

std::vector<double> Communicator::concatenate(std::vector<double> const &local) const {
  if (m_size == 1)
    return local;
  auto const [sizes, offsets] = join_counts(local.size(), m_size, "Communicator::concatenate");
  std::vector<double> out(static_cast<std::size_t>(offsets.back()) + sizes.back());
  MPI_Allgatherv(local.data(), sizes[m_rank], MPI_DOUBLE, out.data(), sizes.data(), offsets.data(),
                 MPI_DOUBLE, MPI_COMM_WORLD);
  return out;
}

std::vector<double> Communicator::gather_to_root(std::vector<double> const &local) const {
  if (m_size == 1)
    return local;
  auto const [sizes, offsets] = join_counts(local.size(), m_size, "Communicator::gather_to_root");
  std::vector<double> out(m_rank == 0 ? static_cast<std::size_t>(offsets.back()) + sizes.back()
                                      : 0);
  MPI_Gatherv(local.data(), sizes[m_rank], MPI_DOUBLE, out.data(), sizes.data(), offsets.data(),
              MPI_DOUBLE, 0, MPI_COMM_WORLD);
  return out;
}

std::string Communicator::broadcast(std::string const &value, int root) const {
  if (m_size == 1)
    return value;
  int length = m_rank == root ? static_cast<int>(value.size()) : 0;
  MPI_Bcast(&length, 1, MPI_INT, root, MPI_COMM_WORLD);
  std::string out = m_rank == root ? value : std::string(static_cast<std::size_t>(length), ' ');
  MPI_Bcast(out.data(), length, MPI_CHAR, root, MPI_COMM_WORLD);
  return out;
}

void Communicator::exchange(double const *send, int dest, double *recv, int source,
                            std::size_t n) const {
  if (dest == m_rank && source == m_rank) {
    std::copy_n(send, n, recv);
    return;
  }
  MPI_Sendrecv(send, static_cast<int>(n), MPI_DOUBLE, dest, 0, recv, static_cast<int>(n),
               MPI_DOUBLE, source, 0, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
}

namespace {
constexpr std::size_t most_per_message = 1u << 30; // MPI counts are ints
} // namespace

void Communicator::send(double const *data, std::size_t n, int dest) const {
  for (std::size_t first = 0; first < n; first += most_per_message)
    MPI_Send(data + first, static_cast<int>(std::min(most_per_message, n - first)), MPI_DOUBLE,
             dest, 1, MPI_COMM_WORLD);
}

void Communicator::receive(double *data, std::size_t n, int source) const {
  for (std::size_t first = 0; first < n; first += most_per_message)
    MPI_Recv(data + first, static_cast<int>(std::min(most_per_message, n - first)), MPI_DOUBLE,
             source, 1, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
}

void Communicator::exchange_with(std::vector<int> const &peers,
                                 std::vector<std::vector<double>> const &send,
                                 std::vector<std::vector<double>> &recv) const {
  std::vector<MPI_Request> requests;
  requests.reserve(2 * peers.size());
  for (std::size_t k = 0; k < peers.size(); ++k) {
    if (recv[k].size() > most_per_message || send[k].size() > most_per_message)
      throw std::length_error("Communicator::exchange_with: more doubles than MPI counts hold");
    requests.emplace_back();
    MPI_Irecv(recv[k].data(), static_cast<int>(recv[k].size()), MPI_DOUBLE, peers[k], 2,
              MPI_COMM_WORLD, &requests.back());
  }
  for (std::size_t k = 0; k < peers.size(); ++k) {
    requests.emplace_back();
    MPI_Isend(send[k].data(), static_cast<int>(send[k].size()), MPI_DOUBLE, peers[k], 2,
              MPI_COMM_WORLD, &requests.back());
  }
  MPI_Waitall(static_cast<int>(requests.size()), requests.data(), MPI_STATUSES_IGNORE);
}

void Communicator::abort(int code) const {
  if (m_size > 1)
    MPI_Abort(MPI_COMM_WORLD, code);
  std::exit(code);
}

Vector3i rank_grid(int ranks, Vector3i const &fixed) {
  int given = 1;
  for (int a = 0; a < 3; ++a) {
    if (fixed[a] < 0)
      throw std::invalid_argument("rank grid: 'node_grid' entries must be >= 0 (0: chosen)");
    given *= fixed[a] > 0 ? fixed[a] : 1;
  }
  if (ranks % given != 0 || (fixed.minCoeff() > 0 && given != ranks))
    throw std::invalid_argument("rank grid: 'node_grid' " + std::to_string(fixed[0]) + " x " +
                                std::to_string(fixed[1]) + " x " + std::to_string(fixed[2]) +
                                " does not fit " + std::to_string(ranks) + " ranks");
  // As MPI_Dims_create (without MPI, which may not be initialised), but the
  // larger factors go to z first: a z layer is contiguous in memory, so the
  // halo messages of a split along z are plane copies, those along x strided
  Vector3i dims = fixed;
  int rest = ranks / given;
  std::vector<int> factors;
  for (int p = 2; rest > 1; ++p)
    for (; rest % p == 0; rest /= p)
      factors.push_back(p);
  for (auto it = factors.rbegin(); it != factors.rend(); ++it) {
    int best = -1;
    for (int a = 2; a >= 0; --a)
      if (fixed[a] == 0 && (best < 0 || std::max(dims[a], 1) < std::max(dims[best], 1)))
        best = a;
    dims[best] = std::max(dims[best], 1) * *it;
  }
  for (int a = 0; a < 3; ++a)
    dims[a] = std::max(dims[a], 1);
  return dims;
}

} // namespace cellflow::communication
