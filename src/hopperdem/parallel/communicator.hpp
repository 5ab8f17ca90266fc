#pragma once
// The MPI ranks a run is spread over, behind the few collective operations the engine and the
// experiment use. Built without MPI (HOPPERDEM_MPI off, or OpenMPI not found) there is one rank
// and every operation is the identity, so the same code runs either way.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <functional>
#include <type_traits>
#include <vector>

namespace hopperdem {

// MPI for the life of the process: the command line and the MPI tests make one in main().
class MpiSession {
public:
  MpiSession(int& argc, char**& argv);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
};

using Bytes = std::vector<std::byte>;

class Communicator {
public:
  // All the processes of the run (MPI_COMM_WORLD), or the one process without MPI.
  static const Communicator& world();
  // This process alone, whatever MPI has: a serial reference beside a distributed run.
  static const Communicator& single();

  int rank() const { return rank_; }
  int size() const { return size_; }
  bool parallel() const { return size_ > 1; }

  // Reductions over the ranks; every rank gets the result.
  double sum(double x) const;
  std::uint64_t sum(std::uint64_t x) const;
  double max(double x) const;
  std::uint64_t max(std::uint64_t x) const;
  bool any(bool x) const;
  void sum_in_place(std::vector<double>& x) const;  // element by element
  void sum_in_place(std::vector<std::uint64_t>& x) const;

  // Every rank's bytes, concatenated in rank order, on every rank (all_gather) or on rank 0
  // (gather: the others get nothing).
  Bytes all_gather(const Bytes& mine) const;
  Bytes gather(const Bytes& mine) const;
  // Every rank's bytes handed to `take` on rank 0, one rank's at a time in rank order (the
  // others' `take` is not called): rank 0 never holds more than its own and one other's.
  void gather_in_turn(const Bytes& mine, const std::function<void(const Bytes&)>& take) const;
  // send[r] goes to rank r; returns what each rank sent this one, by rank.
  std::vector<Bytes> all_to_all(const std::vector<Bytes>& send) const;
  // Sends to and receives from up to two neighbours at once (a rank < 0: none).
  void exchange(int below, const Bytes& to_below, Bytes& from_below, int above, const Bytes& to_above,
                Bytes& from_above) const;
  // Ends every rank's process (an error one rank alone has met); one rank: returns.
  void abort(int exit_code) const;

private:
  explicit Communicator(bool world);
  int rank_ = 0, size_ = 1;
};

// Trivially copyable records to and from bytes.
template <class T>
void append_records(Bytes& out, const T* records, std::size_t count) {
  static_assert(std::is_trivially_copyable_v<T>);
  const std::size_t at = out.size();
  out.resize(at + count * sizeof(T));
  if (count) std::memcpy(out.data() + at, records, count * sizeof(T));
}
template <class T>
void append_records(Bytes& out, const std::vector<T>& records) {
  append_records(out, records.data(), records.size());
}
template <class T>
std::vector<T> read_records(const Bytes& in) {
  static_assert(std::is_trivially_copyable_v<T>);
  std::vector<T> records(in.size() / sizeof(T));
  if (!records.empty()) std::memcpy(records.data(), in.data(), records.size() * sizeof(T));
  return records;
}
template <class T>
std::vector<T> all_gather_records(const Communicator& comm, const std::vector<T>& mine) {
  if (!comm.parallel()) return mine;
  Bytes bytes;
  append_records(bytes, mine);
  return read_records<T>(comm.all_gather(bytes));
}

}  // namespace hopperdem
