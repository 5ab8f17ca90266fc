#include "hopperdem/session/memory.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "hopperdem/measure/field_map.hpp"
#include "hopperdem/sim/simulation.hpp"

namespace hopperdem {

namespace {

// Pairs per particle within `ratio` times the mean diameter d plus `skin`: half the particles
// of a settled bed (solid fraction 0.64 in 3D, 0.82 in 2D, its particles' mean volume from the
// size distribution) between 0.85 d, nearer than which there are no centres, and that reach.
// Small particles of a mixture pack more centres within the skin, which is a length, not a ratio.
double pairs_per_particle(int dimension, const SizeDistribution& sizes, double ratio, double skin) {
  const double d = sizes.mean_diameter(), reach = ratio * d + skin, core = 0.85 * d;
  const double volume = sizes.mean_power(dimension);
  if (dimension == 2)
    return 0.5 * (0.82 / (std::numbers::pi / 4 * volume)) * std::numbers::pi * (reach * reach - core * core);
  return 0.5 * (0.64 / (std::numbers::pi / 6 * volume)) * (4.0 / 3.0) * std::numbers::pi *
         (reach * reach * reach - core * core * core);
}

template <int D>
MemoryEstimate estimate(const Settings& s) {
  NeighborList<D> grid;
  const Container<D> container = build_container<D>(s);
  configure_neighbor_grid(grid, engine_settings(s), container);
  const double n = std::max(s.count, 0);
  const double threads = resolve_threads(s.threads);
  const double cutoff = cutoff_ratio(s.law);
  const double pairs = n * pairs_per_particle(D, s.sizes, cutoff, s.skin);
  const double near = n * pairs_per_particle(D, s.sizes, cutoff, NeighborList<D>::kContactSkinFraction * s.skin);
  const double contacts = n * pairs_per_particle(D, s.sizes, cutoff, 0.0);

  MemoryEstimate m;
  // Particles<D>: five vectors, five scalars, id, flag, wall histories; the lists' reference
  // positions, cell index and slot; a removal flag; each extra thread's force and torque buffer;
  // a sort's key and order; the vector pair pass's rows; the rebuild's copy of the positions and
  // diameters in cell order.
  const double per_particle = 3.0 * sizeof(Vec<D>) + 2.0 * sizeof(Spin<D>) + 5.0 * sizeof(double) +
                              sizeof(ParticleId) + 2.0 + sizeof(WallHistory<D>) + 2.0 * sizeof(Vec<D>) + 2.0 * sizeof(int) +
                              (threads - 1.0) * (sizeof(Vec<D>) + sizeof(Spin<D>)) + 20.0 + sizeof(ParticleRows) +
                              sizeof(Vec<D>) + sizeof(double);
  m.particles = n * per_particle;
  // Each pair: indices and id key, plus its copy in a thread's part while rebuilding; each
  // entry of the contact list (within the cut-off plus the contact skin): its entry, indices
  // and history, and the previous list's entry and history while it is made anew; each
  // contact's history carried over a rebuild. A rolling spring and a cohesion model's bond
  // add theirs beside δ_t.
  using Pair = typename NeighborList<D>::Pair;
  const double extra = (std::visit([](const auto& r) { return r.kHistory; }, s.rolling) ? sizeof(Spin<D>) : 0.0) +
                       (std::visit([](const auto& c) { return c.kBond; }, s.cohesion) ? sizeof(double) : 0.0);
  m.pairs = pairs * (2.0 * sizeof(Pair) + sizeof(PairKey)) +
            near * (3.0 * sizeof(std::uint32_t) + sizeof(Pair) + 2.0 * sizeof(Vec<D>) + 2.0 * extra) +
            contacts * (sizeof(PairKey) + sizeof(Vec<D>) + sizeof(std::uint32_t) + extra);
  m.grid = static_cast<double>(grid.cell_count()) * 3.0 * sizeof(int);
  // A snapshot lists every contact twice (the threads' lists and their merge).
  m.records = s.snapshot_times.empty() && s.snapshot_interval <= 0 ? 0.0 : 2.0 * contacts * sizeof(ContactRecord<D>);
  // The discharge events and their CSV rows (~40 characters), a time-series row (~150) per interval.
  const double rows = s.timeseries_interval > 0 ? s.stop / s.timeseries_interval : 0.0;
  m.outputs = n * (sizeof(DischargeEvent) + 40.0) + rows * 150.0;
  // The fields' sample points (and their unsorted copy while binned), two windows' sums, and
  // a derived map of about forty numbers per pixel while it is written.
  if (s.fields.enabled) {
    const FieldGridGeometry g = field_grid_geometry(s.fields, resolve_field_grid<D>(s.fields.grid, s), container);
    m.fields = 2.0 * field_sample_count(g) * sizeof(SamplePoint<D>) +
               g.pixels() * (2.0 * sizeof(CgSums<D>) + 40.0 * sizeof(double));
  }
  return m;
}

}  // namespace

MemoryEstimate estimate_memory(const Settings& settings) {
  return settings.dimension == 2 ? estimate<2>(settings) : estimate<3>(settings);
}

double machine_memory() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  return pages > 0 && page > 0 ? static_cast<double>(pages) * static_cast<double>(page) : 0.0;
}

std::string format_bytes(double bytes) {
  if (bytes >= 1024.0 * 1024 * 1024) return fmt::format("{:.3g} GiB", bytes / (1024.0 * 1024 * 1024));
  if (bytes >= 1024.0 * 1024) return fmt::format("{:.3g} MiB", bytes / (1024.0 * 1024));
  return fmt::format("{:.3g} kB", bytes / 1024.0);
}

std::string MemoryEstimate::describe() const {
  return fmt::format("{}: particles {}, pair list {}, neighbour grid {}, snapshot contacts {}, outputs {}, fields {}",
                     format_bytes(total()), format_bytes(particles), format_bytes(pairs), format_bytes(grid),
                     format_bytes(records), format_bytes(outputs), format_bytes(fields));
}

}  // namespace hopperdem
