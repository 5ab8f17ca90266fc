#pragma once
// OpenMP helpers that also build without OpenMP (then everything runs on one thread).
#ifdef _OPENMP
#include <omp.h>
#endif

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

// The threads a run uses for `requested` (0: every core).
inline int resolve_threads(int requested) {
#ifdef _OPENMP
  return requested > 0 ? requested : omp_get_num_procs();
#else
  (void)requested;
  return 1;
#endif
}

}  // namespace hopperdem
