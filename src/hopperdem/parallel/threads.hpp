#pragma once
// OpenMP helpers that also build without OpenMP (then everything runs on one thread).
#ifdef _OPENMP
#include <omp.h>
#endif

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <thread>
#include <vector>

namespace hopperdem {

// The thread's number inside a parallel region.
inline int thread_index() {
#ifdef _OPENMP
  return omp_get_thread_num();
#else
  return 0;
#endif
}

// The number of threads of the parallel region it is called in.
inline int thread_count() {
#ifdef _OPENMP
  return omp_get_num_threads();
#else
  return 1;
#endif
}

// body() on `threads` OpenMP threads, and on one without a team at all: libgomp's team of one
// still makes a futex call per region (1 to 4 microseconds on these machines), as long as a
// small bed's whole step, and a step has some ten regions. Worksharing inside body (omp for)
// then runs the whole range on the calling thread.
template <class Body>
void in_parallel(int threads, Body&& body) {
#ifdef _OPENMP
  if (threads > 1) {
#pragma omp parallel num_threads(threads)
    body();
    return;
  }
#else
  (void)threads;
#endif
  body();
}

// body(i) for every i in [0, n), each thread over a contiguous share (schedule(static)).
template <class Body>
void parallel_for(int threads, std::size_t n, Body&& body) {
  if (threads <= 1) {
    for (std::size_t i = 0; i < n; ++i) body(i);
    return;
  }
#pragma omp parallel for num_threads(threads) schedule(static)
  for (std::size_t i = 0; i < n; ++i) body(i);
}

// The parts joined in share order into `result`.
template <class T>
void join_in_order(const std::vector<std::vector<T>>& parts, std::vector<T>& result) {
  result.clear();
  for (const auto& part : parts) result.insert(result.end(), part.begin(), part.end());
}

// Calls visit(k, part) for every k in [0, count) on `threads` threads, each over a contiguous
// share into its own part (kept in `parts` between calls, so its memory is reused), and joins
// the parts in share order into `result`: the same result for any thread count.
template <class T, class Visit>
void collect_in_order(std::size_t count, int threads, std::vector<std::vector<T>>& parts, std::vector<T>& result,
                      Visit&& visit) {
  parts.resize(static_cast<std::size_t>(threads));
  in_parallel(threads, [&] {
    // The part grows on this thread's stack: the parts' own ends share cache lines, and each
    // thread writing its end there slowed the other's search (false sharing).
    auto& part = parts[static_cast<std::size_t>(thread_index())];
    std::vector<T> mine = std::move(part);
    mine.clear();
#pragma omp for schedule(static)
    for (std::size_t k = 0; k < count; ++k) visit(k, mine);
    part = std::move(mine);
  });
  join_in_order(parts, result);
}

// The k in [0, count) for which keep(k), in order, found on `threads` threads over contiguous
// shares without a branch per k (each k is written, and the end moved on if it is kept).
template <class Keep>
void select_in_order(std::size_t count, int threads, std::vector<std::vector<std::uint32_t>>& parts,
                     std::vector<std::uint32_t>& result, Keep&& keep) {
  parts.resize(static_cast<std::size_t>(threads));
  in_parallel(threads, [&] {
    const auto share = static_cast<std::size_t>(thread_index()), shares = static_cast<std::size_t>(thread_count());
    const std::size_t begin = count * share / shares, end = count * (share + 1) / shares;
    auto& mine = parts[share];
    mine.resize(end - begin);
    std::size_t kept = 0;
    for (std::size_t k = begin; k < end; ++k) {
      mine[kept] = static_cast<std::uint32_t>(k);
      kept += keep(k) ? 1 : 0;
    }
    mine.resize(kept);
  });
  join_in_order(parts, result);
}

// The threads a run uses for `requested` (0: OMP_NUM_THREADS where it is set, as in any OpenMP
// program, else every core this process may use, shared with the other MPI ranks on this machine
// unless mpirun bound each rank to its own cores).
inline int resolve_threads(int requested) {
#ifdef _OPENMP
  if (requested > 0) return requested;
  if (const char* set = std::getenv("OMP_NUM_THREADS"); set && std::atoi(set) > 0) return std::atoi(set);
  const int usable = omp_get_num_procs();
  if (usable < static_cast<int>(std::thread::hardware_concurrency())) return usable;  // bound by mpirun
  const char* local_ranks = std::getenv("OMPI_COMM_WORLD_LOCAL_SIZE");
  return std::max(1, usable / (local_ranks ? std::max(1, std::atoi(local_ranks)) : 1));
#else
  (void)requested;
  return 1;
#endif
}

}  // namespace hopperdem
