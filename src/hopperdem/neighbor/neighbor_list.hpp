#pragma once
// Cell binning plus a Verlet pair list with a skin (SPEC via issue: rebuilt when a particle
// has moved more than half the skin, and after insertion; removal only renumbers it).
//
// The list is a flat array of pairs, each oriented so that id[i] < id[j], with the pair's
// tangential history stored beside it in list order: the force loop reads its history with
// no lookup. Each pair also stores its id key, so a rebuild carries the history over by a
// sorted merge on permanent ids — valid even after particles were removed or re-ordered
// (and, later, migrated between processes).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "hopperdem/contact/pair_kernel.hpp"
#include "hopperdem/io/errors.hpp"
#include "hopperdem/parallel/threads.hpp"
#include "hopperdem/particles/particles.hpp"

namespace hopperdem {

struct PairKey {
  ParticleId lo, hi;
  friend bool operator<(const PairKey& a, const PairKey& b) { return a.lo < b.lo || (a.lo == b.lo && a.hi < b.hi); }
  friend bool operator==(const PairKey&, const PairKey&) = default;
};

template <int D>
class NeighborList {
public:
  using Pair = PairIndices;

  // The grid covers [lower, upper]; particles outside are clamped into the border cells
  // (the simulation stops runs whose particles escape long before that matters).
  // cell_size must be at least the largest cut-off plus the skin.
  static constexpr double kMaxCells = 2e8;

  void configure(const Vec<D>& lower, const Vec<D>& upper, double largest_cutoff, double skin) {
    lower_ = lower;
    skin_ = skin;
    cell_size_ = largest_cutoff + skin;
    double cells = 1;
    for (int k = 0; k < D; ++k) {
      const double across = std::max(1.0, std::floor((upper[k] - lower[k]) / cell_size_));
      cells *= across;
      cells_[k] = static_cast<int>(std::min(across, 1e9));
    }
    // Cells are indexed by int and each costs 8 bytes at every rebuild: refuse a grid that
    // would not fit instead of overflowing.
    if (cells > kMaxCells)
      throw InputError(fmt::format("the container ({} across in cells of {:.3g}) needs {:.3g} neighbour cells, more "
                                   "than the {:.3g} allowed: is a length in the scenario far too large?",
                                   fmt::join((upper - lower).c, " x "), cell_size_, cells, kMaxCells));
    cell_count_total_ = static_cast<int>(cells);
    invalidate();
  }

  // Forces the next `update` to rebuild (insertion, re-ordering).
  void invalidate() { valid_ = false; }

  // Follows the particles' own stable removal (`remove[i]` set: slot i goes): the pairs of the
  // removed particles go and the rest are renumbered, histories kept beside them. The list
  // stays a valid superset of the contacts, so removal costs no rebuild (the outlet removes a
  // particle every few steps). Call before the particles' `remove_flagged`.
  void remove_particles(const std::vector<char>& remove) {
    ++revision_;
    if (!valid_) return;
    new_index_.resize(remove.size());
    std::uint32_t kept = 0;
    for (std::size_t i = 0; i < remove.size(); ++i) {
      new_index_[i] = kept;
      if (!remove[i]) reference_[kept++] = reference_[i];
    }
    reference_.resize(kept);
    std::size_t out = 0;
    for (std::size_t k = 0; k < pairs_.size(); ++k) {
      const Pair pair = pairs_[k];
      if (remove[pair.i] || remove[pair.j]) continue;
      pairs_[out] = {new_index_[pair.i], new_index_[pair.j]};
      keys_[out] = keys_[k];
      history_[out] = history_[k];
      ++out;
    }
    pairs_.resize(out);
    keys_.resize(out);
    history_.resize(out);
  }

  // Rebuilds if needed; returns true if it did.
  bool update(const Particles<D>& p, double cutoff_ratio, int threads = 1) {
    if (!needs_rebuild(p, threads)) return false;
    rebuild(p, cutoff_ratio, threads);
    return true;
  }

  // After insertion or removal, or once a particle has moved more than half the skin.
  bool needs_rebuild(const Particles<D>& p, int threads = 1) const { return !valid_ || moved_past_half_skin(p, threads); }

  // The index of the cell holding x, in the grid's storage order: sorting particles by it puts
  // neighbours close together in memory.
  std::int64_t cell_key(const Vec<D>& x) const { return cell_of(x); }

  const std::vector<Pair>& pairs() const { return pairs_; }
  std::vector<Vec<D>>& history() { return history_; }
  const std::vector<Vec<D>>& history() const { return history_; }
  const std::vector<PairKey>& keys() const { return keys_; }
  std::uint64_t rebuilds() const { return rebuilds_; }
  // Changes whenever the pairs do (a rebuild, a removal's renumbering, a load).
  std::uint64_t revision() const { return revision_; }
  int cell_count() const { return cell_count_total_; }
  double skin() const { return skin_; }

  // Saves or loads the list itself, not just the histories: a resumed run must sum its forces
  // in the same order as the uninterrupted one to be bit-for-bit the same.
  template <class Archive>
  void transfer(Archive& archive, const Particles<D>& particles) {
    const std::size_t particle_count = particles.size();
    archive(pairs_);
    archive(keys_);
    archive(history_);
    archive(reference_);
    archive.bounded(valid_, 2);
    archive(rebuilds_);
    if constexpr (Archive::loading) {
      ++revision_;
      if (keys_.size() != pairs_.size() || history_.size() != pairs_.size())
        archive.fail("pair list, keys and histories of different lengths");
      if (valid_ && reference_.size() != particle_count) archive.fail("neighbour reference positions do not match the particles");
      for (const Pair& pair : pairs_)
        if (pair.i >= particle_count || pair.j >= particle_count) archive.fail("a pair of particles that do not exist");
    }
  }

  // Looks up the stored δ_t of a pair of ids (zero if none); for tests and measurements.
  Vec<D> history_of(ParticleId a, ParticleId b) const {
    const PairKey key{std::min(a, b), std::max(a, b)};
    for (std::size_t k = 0; k < keys_.size(); ++k)
      if (keys_[k] == key) return a < b ? history_[k] : -history_[k];
    return {};
  }

private:
  bool moved_past_half_skin(const Particles<D>& p, int threads) const {
    const double limit = 0.25 * skin_ * skin_;
    const std::size_t n = p.size();
    bool moved = false;
#pragma omp parallel for num_threads(threads) schedule(static) reduction(|| : moved)
    for (std::size_t i = 0; i < n; ++i) moved = moved || norm2(p.position[i] - reference_[i]) > limit;
    return moved;
  }

  int cell_of(const Vec<D>& x) const {
    int index = 0;
    for (int k = D - 1; k >= 0; --k) {
      const int c = std::clamp(static_cast<int>(std::floor((x[k] - lower_[k]) / cell_size_)), 0, cells_[k] - 1);
      index = index * cells_[k] + c;
    }
    return index;
  }

public:
  // Bins the particles and lists every pair closer than its cut-off plus the skin; each
  // thread searches a contiguous range of particles and the ranges are joined in order, so
  // the list is the same for any thread count.
  void rebuild(const Particles<D>& p, double cutoff_ratio, int threads = 1) {
    // Keep the live histories, bucketed by their lower id (a counting sort: linear, where a
    // comparison sort of every contact at every rebuild was a fifth of the rebuild's time).
    std::size_t live = 0;
    ParticleId largest_id = 0;
    for (std::size_t k = 0; k < keys_.size(); ++k)
      if (norm2(history_[k]) > 0.0) {
        ++live;
        largest_id = std::max(largest_id, keys_[k].lo);
      }
    bucket_start_.assign(live ? largest_id + 2 : 1, 0);
    for (std::size_t k = 0; k < keys_.size(); ++k)
      if (norm2(history_[k]) > 0.0) ++bucket_start_[keys_[k].lo + 1];
    for (std::size_t b = 1; b < bucket_start_.size(); ++b) bucket_start_[b] += bucket_start_[b - 1];
    carried_.resize(live);
    fill_buckets_.assign(bucket_start_.begin(), bucket_start_.end());
    for (std::size_t k = 0; k < keys_.size(); ++k)
      if (norm2(history_[k]) > 0.0) carried_[fill_buckets_[keys_[k].lo]++] = {keys_[k], history_[k]};

    // Counting sort of particles into cells (finding the cells, the costly part, in parallel).
    const std::size_t n = p.size();
    particle_cell_.resize(n);
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::size_t i = 0; i < n; ++i) particle_cell_[i] = cell_of(p.position[i]);
    cell_start_.assign(cell_count_total_ + 1, 0);
    for (std::size_t i = 0; i < n; ++i) ++cell_start_[particle_cell_[i] + 1];
    for (int c = 0; c < cell_count_total_; ++c) cell_start_[c + 1] += cell_start_[c];
    cell_members_.resize(n);
    fill_.assign(cell_start_.begin(), cell_start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i) cell_members_[fill_[particle_cell_[i]]++] = static_cast<std::uint32_t>(i);

    thread_pairs_.resize(threads);
#pragma omp parallel num_threads(threads)
    {
      auto& mine = thread_pairs_[thread_index()];
      mine.clear();
#pragma omp for schedule(static)
      for (std::size_t i = 0; i < n; ++i) {
        int coords[3] = {0, 0, 0};
        int rest = particle_cell_[i];
        for (int k = 0; k < D; ++k) {
          coords[k] = rest % cells_[k];
          rest /= cells_[k];
        }
        visit_stencil(coords, [&](int cell) {
          for (int m = cell_start_[cell]; m < cell_start_[cell + 1]; ++m) {
            const std::uint32_t j = cell_members_[m];
            if (j <= i) continue;
            const double reach = cutoff_ratio * 0.5 * (p.diameter[i] + p.diameter[j]) + skin_;
            if (norm2(p.position[j] - p.position[i]) >= reach * reach) continue;
            if (p.id[i] < p.id[j]) mine.push_back({static_cast<std::uint32_t>(i), j});
            else mine.push_back({j, static_cast<std::uint32_t>(i)});
          }
        });
      }
    }
    pairs_.clear();
    for (const auto& part : thread_pairs_) pairs_.insert(pairs_.end(), part.begin(), part.end());

    keys_.resize(pairs_.size());
    history_.assign(pairs_.size(), Vec<D>{});
    const std::size_t pair_count = pairs_.size();
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::size_t k = 0; k < pair_count; ++k) {
      const std::uint32_t i = pairs_[k].i, j = pairs_[k].j;
      keys_[k] = {p.id[i], p.id[j]};
      // Only a pair inside its cut-off can have a history (it is deleted beyond): the others
      // need no search.
      const double cutoff = cutoff_ratio * 0.5 * (p.diameter[i] + p.diameter[j]);
      const ParticleId lo = keys_[k].lo;
      if (lo + 1 >= bucket_start_.size() || norm2(p.position[j] - p.position[i]) >= cutoff * cutoff) continue;
      for (std::uint32_t e = bucket_start_[lo]; e < bucket_start_[lo + 1]; ++e)
        if (carried_[e].key.hi == keys_[k].hi) history_[k] = carried_[e].displacement;
    }
    reference_ = p.position;
    valid_ = true;
    ++rebuilds_;
    ++revision_;
  }

private:
  template <class Visit>
  void visit_stencil(const int* coords, Visit&& visit) const {
    if constexpr (D == 2) {
      for (int dy = -1; dy <= 1; ++dy) {
        const int y = coords[1] + dy;
        if (y < 0 || y >= cells_[1]) continue;
        for (int dx = -1; dx <= 1; ++dx) {
          const int x = coords[0] + dx;
          if (x < 0 || x >= cells_[0]) continue;
          visit(y * cells_[0] + x);
        }
      }
    } else {
      for (int dz = -1; dz <= 1; ++dz) {
        const int z = coords[2] + dz;
        if (z < 0 || z >= cells_[2]) continue;
        for (int dy = -1; dy <= 1; ++dy) {
          const int y = coords[1] + dy;
          if (y < 0 || y >= cells_[1]) continue;
          for (int dx = -1; dx <= 1; ++dx) {
            const int x = coords[0] + dx;
            if (x < 0 || x >= cells_[0]) continue;
            visit((z * cells_[1] + y) * cells_[0] + x);
          }
        }
      }
    }
  }

  struct Carried {
    PairKey key;
    Vec<D> displacement;
  };

  Vec<D> lower_{};
  int cells_[3] = {1, 1, 1};
  int cell_count_total_ = 1;
  double cell_size_ = 1.0;
  double skin_ = 0.3;
  bool valid_ = false;
  std::uint64_t rebuilds_ = 0;
  std::uint64_t revision_ = 0;

  std::vector<Pair> pairs_;
  std::vector<PairKey> keys_;
  std::vector<Vec<D>> history_;
  std::vector<Vec<D>> reference_;
  // scratch kept between rebuilds to avoid reallocation
  std::vector<Carried> carried_;
  std::vector<std::uint32_t> bucket_start_, fill_buckets_;  // carried_ by lower id
  std::vector<int> cell_start_, fill_, particle_cell_;
  std::vector<std::uint32_t> cell_members_, new_index_;
  std::vector<std::vector<Pair>> thread_pairs_;
};

}  // namespace hopperdem
