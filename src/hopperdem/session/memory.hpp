#pragma once
// What a run will hold in memory, estimated from its settings before it starts, so that a
// scenario too large for the machine is refused by `check` and `run` with the figures instead
// of failing hours in. Sizes come from the engine's own types; the number of neighbour pairs
// per particle from the density of a settled bed inside the neighbour reach (bench_runs'
// peak memory per particle is the measurement it is checked against, docs/performance.md).
#include <cstdint>
#include <string>

#include "hopperdem/sim/settings.hpp"

namespace hopperdem {

struct MemoryEstimate {
  double particles = 0;  // the particle arrays, the list's reference positions, binning, thread buffers
  double pairs = 0;      // the pair list with keys and histories, and a rebuild's scratch
  double grid = 0;       // the neighbour cells
  double records = 0;    // a snapshot's contact list
  double outputs = 0;    // rows kept for the CSV outputs, discharge events
  double fields = 0;     // the coarse-grained fields' sample points and the windows' sums
  double total() const { return particles + pairs + grid + records + outputs + fields; }
  std::string describe() const;  // "1.2 GiB: particles 0.6 GiB, pair list ..."
};

// Throws InputError where the neighbour grid is too large to index (as the run would).
MemoryEstimate estimate_memory(const Settings& settings);

// Physical memory of this machine, in bytes (0 if unknown).
double machine_memory();

// "1.23 GiB", "456 MiB", "789 kB".
std::string format_bytes(double bytes);

}  // namespace hopperdem
