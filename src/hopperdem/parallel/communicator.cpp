#include "hopperdem/parallel/communicator.hpp"

#include <cstdlib>
#include <limits>

#ifdef HOPPERDEM_HAVE_MPI
#include <mpi.h>
#endif

namespace hopperdem {

#ifdef HOPPERDEM_HAVE_MPI

namespace {

// Byte counts travel as int (MPI's count type): a message over 2 GiB is split by the callers
// long before a rank holds that much, so this is only a check.
int count_of(std::size_t bytes) {
  if (bytes > static_cast<std::size_t>(std::numeric_limits<int>::max())) MPI_Abort(MPI_COMM_WORLD, 3);
  return static_cast<int>(bytes);
}

std::vector<int> displacements(const std::vector<int>& counts) {
  std::vector<int> at(counts.size(), 0);
  for (std::size_t r = 1; r < counts.size(); ++r) at[r] = at[r - 1] + counts[r - 1];
  return at;
}

}  // namespace

MpiSession::MpiSession(int& argc, char**& argv) {
  // Started by hand, the program is one process: no MPI at all (a singleton MPI_Init would
  // start a helper daemon and cost a tenth of a second on every command).
  const bool launched = std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMIX_RANK") || std::getenv("PMI_SIZE");
  if (!launched) return;
  int provided = 0;
  // Only the main thread calls MPI; OpenMP threads work between the calls.
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
}
MpiSession::~MpiSession() {
  int initialized = 0, finalized = 0;
  MPI_Initialized(&initialized);
  MPI_Finalized(&finalized);
  if (initialized && !finalized) MPI_Finalize();
}

Communicator::Communicator(bool world) {
  if (!world) return;
  int initialized = 0;
  MPI_Initialized(&initialized);
  if (!initialized) return;  // a program that made no MpiSession (unit tests): one rank
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

double Communicator::sum(double x) const {
  if (parallel()) MPI_Allreduce(MPI_IN_PLACE, &x, 1, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
  return x;
}
std::uint64_t Communicator::sum(std::uint64_t x) const {
  if (parallel()) MPI_Allreduce(MPI_IN_PLACE, &x, 1, MPI_UINT64_T, MPI_SUM, MPI_COMM_WORLD);
  return x;
}
double Communicator::max(double x) const {
  if (parallel()) MPI_Allreduce(MPI_IN_PLACE, &x, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  return x;
}
std::uint64_t Communicator::max(std::uint64_t x) const {
  if (parallel()) MPI_Allreduce(MPI_IN_PLACE, &x, 1, MPI_UINT64_T, MPI_MAX, MPI_COMM_WORLD);
  return x;
}
bool Communicator::any(bool x) const {
  int flag = x ? 1 : 0;
  if (parallel()) MPI_Allreduce(MPI_IN_PLACE, &flag, 1, MPI_INT, MPI_LOR, MPI_COMM_WORLD);
  return flag != 0;
}
void Communicator::sum_in_place(std::vector<double>& x) const {
  if (parallel() && !x.empty())
    MPI_Allreduce(MPI_IN_PLACE, x.data(), count_of(x.size()), MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
}
void Communicator::sum_in_place(std::vector<std::uint64_t>& x) const {
  if (parallel() && !x.empty())
    MPI_Allreduce(MPI_IN_PLACE, x.data(), count_of(x.size()), MPI_UINT64_T, MPI_SUM, MPI_COMM_WORLD);
}

Bytes Communicator::all_gather(const Bytes& mine) const {
  if (!parallel()) return mine;
  std::vector<int> counts(size_);
  const int count = count_of(mine.size());
  MPI_Allgather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
  const std::vector<int> at = displacements(counts);
  Bytes all(static_cast<std::size_t>(at.back()) + counts.back());
  MPI_Allgatherv(mine.data(), count, MPI_BYTE, all.data(), counts.data(), at.data(), MPI_BYTE, MPI_COMM_WORLD);
  return all;
}

Bytes Communicator::gather(const Bytes& mine) const {
  if (!parallel()) return mine;
  std::vector<int> counts(size_);
  const int count = count_of(mine.size());
  MPI_Gather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  const std::vector<int> at = displacements(counts);
  Bytes all(rank_ == 0 ? static_cast<std::size_t>(at.back()) + counts.back() : 0);
  MPI_Gatherv(mine.data(), count, MPI_BYTE, all.data(), counts.data(), at.data(), MPI_BYTE, 0, MPI_COMM_WORLD);
  return all;
}

void Communicator::gather_in_turn(const Bytes& mine, const std::function<void(const Bytes&)>& take) const {
  constexpr int kTag = 4;  // apart from exchange()'s
  if (rank_ != 0) {
    MPI_Send(mine.data(), count_of(mine.size()), MPI_BYTE, 0, kTag, MPI_COMM_WORLD);
    return;
  }
  take(mine);
  Bytes part;
  for (int r = 1; r < size_; ++r) {
    MPI_Status status;
    MPI_Probe(r, kTag, MPI_COMM_WORLD, &status);
    int count = 0;
    MPI_Get_count(&status, MPI_BYTE, &count);
    part.resize(static_cast<std::size_t>(count));
    MPI_Recv(part.data(), count, MPI_BYTE, r, kTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    take(part);
  }
}

std::vector<Bytes> Communicator::all_to_all(const std::vector<Bytes>& send) const {
  if (!parallel()) return send;
  std::vector<int> send_counts(size_), receive_counts(size_);
  for (int r = 0; r < size_; ++r) send_counts[r] = count_of(send[r].size());
  MPI_Alltoall(send_counts.data(), 1, MPI_INT, receive_counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
  const std::vector<int> send_at = displacements(send_counts), receive_at = displacements(receive_counts);
  Bytes out, in(static_cast<std::size_t>(receive_at.back()) + receive_counts.back());
  for (const Bytes& part : send) out.insert(out.end(), part.begin(), part.end());
  MPI_Alltoallv(out.data(), send_counts.data(), send_at.data(), MPI_BYTE, in.data(), receive_counts.data(),
                receive_at.data(), MPI_BYTE, MPI_COMM_WORLD);
  std::vector<Bytes> received(size_);
  for (int r = 0; r < size_; ++r)
    received[r].assign(in.begin() + receive_at[r], in.begin() + receive_at[r] + receive_counts[r]);
  return received;
}

void Communicator::exchange(int below, const Bytes& to_below, Bytes& from_below, int above, const Bytes& to_above,
                            Bytes& from_above) const {
  // The sizes first, then the bytes; MPI_PROC_NULL makes a missing neighbour a no-op.
  const int down = below < 0 ? MPI_PROC_NULL : below, up = above < 0 ? MPI_PROC_NULL : above;
  std::uint64_t sizes_out[2] = {to_below.size(), to_above.size()}, size_from_below = 0, size_from_above = 0;
  MPI_Request requests[4];
  MPI_Irecv(&size_from_below, 1, MPI_UINT64_T, down, 1, MPI_COMM_WORLD, &requests[0]);
  MPI_Irecv(&size_from_above, 1, MPI_UINT64_T, up, 0, MPI_COMM_WORLD, &requests[1]);
  MPI_Isend(&sizes_out[0], 1, MPI_UINT64_T, down, 0, MPI_COMM_WORLD, &requests[2]);
  MPI_Isend(&sizes_out[1], 1, MPI_UINT64_T, up, 1, MPI_COMM_WORLD, &requests[3]);
  MPI_Waitall(4, requests, MPI_STATUSES_IGNORE);
  from_below.resize(below < 0 ? 0 : size_from_below);
  from_above.resize(above < 0 ? 0 : size_from_above);
  MPI_Irecv(from_below.data(), count_of(from_below.size()), MPI_BYTE, down, 3, MPI_COMM_WORLD, &requests[0]);
  MPI_Irecv(from_above.data(), count_of(from_above.size()), MPI_BYTE, up, 2, MPI_COMM_WORLD, &requests[1]);
  MPI_Isend(to_below.data(), count_of(to_below.size()), MPI_BYTE, down, 2, MPI_COMM_WORLD, &requests[2]);
  MPI_Isend(to_above.data(), count_of(to_above.size()), MPI_BYTE, up, 3, MPI_COMM_WORLD, &requests[3]);
  MPI_Waitall(4, requests, MPI_STATUSES_IGNORE);
}

void Communicator::abort(int exit_code) const {
  if (parallel()) MPI_Abort(MPI_COMM_WORLD, exit_code);
}

#else  // one process

MpiSession::MpiSession(int&, char**&) {}
MpiSession::~MpiSession() = default;
Communicator::Communicator(bool) {}
double Communicator::sum(double x) const { return x; }
std::uint64_t Communicator::sum(std::uint64_t x) const { return x; }
double Communicator::max(double x) const { return x; }
std::uint64_t Communicator::max(std::uint64_t x) const { return x; }
bool Communicator::any(bool x) const { return x; }
void Communicator::sum_in_place(std::vector<double>&) const {}
void Communicator::sum_in_place(std::vector<std::uint64_t>&) const {}
Bytes Communicator::all_gather(const Bytes& mine) const { return mine; }
Bytes Communicator::gather(const Bytes& mine) const { return mine; }
void Communicator::gather_in_turn(const Bytes& mine, const std::function<void(const Bytes&)>& take) const {
  take(mine);
}
std::vector<Bytes> Communicator::all_to_all(const std::vector<Bytes>& send) const { return send; }
void Communicator::exchange(int, const Bytes&, Bytes& from_below, int, const Bytes&, Bytes& from_above) const {
  from_below.clear();
  from_above.clear();
}
void Communicator::abort(int) const {}

#endif

const Communicator& Communicator::world() {
  static const Communicator world(true);  // made after the MpiSession, on first use
  return world;
}
const Communicator& Communicator::single() {
  static const Communicator single(false);
  return single;
}

}  // namespace hopperdem
