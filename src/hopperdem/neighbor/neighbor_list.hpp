#pragma once
// Cell binning plus a Verlet pair list with a skin (SPEC via issue: rebuilt when a particle
// has moved more than half the skin, and after insertion; removal only renumbers it), and
// inside it the contact list the force loop runs over.
//
// The pair list is a flat array of pairs, each oriented so that id[i] < id[j], with its id
// key. The contact list holds, in pair-list order, the entries within the cut-off plus a thin
// contact skin (a tenth of the skin), each with its tangential history beside it: the force
// loop reads its history with no lookup, and entries that cannot touch cost it nothing. It is
// made anew from the pair list once a particle has moved half the contact skin. An entry left
// out is farther than its cut-off plus the contact skin, and until the next refresh each of its
// particles moves less than half of that: it cannot touch, its history is zero, and the forces
// are those of a loop over the whole pair list, summed in the same order. A rebuild carries
// the histories over by their id keys — valid even after particles were removed or re-ordered
// (and, later, migrated between processes). A rolling model with a history (EpsdRolling) keeps
// its torque beside δ_t, in a second array moved with the first (keep_rolling_history); a
// cohesion model its bond, in a third (keep_bonds), and the lists reach as far beyond the cut-off
// as a bond may hold.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "hopperdem/contact/pair_kernel.hpp"
#include "hopperdem/errors.hpp"
#include "hopperdem/parallel/threads.hpp"
#include "hopperdem/particles/particles.hpp"

namespace hopperdem {

struct PairKey {
  ParticleId lo, hi;
  friend bool operator<(const PairKey& a, const PairKey& b) { return a.lo < b.lo || (a.lo == b.lo && a.hi < b.hi); }
  friend bool operator==(const PairKey&, const PairKey&) = default;
};

// Where a periodic container's images lie among the particles (sim/domain.hpp): slots from
// `first` on, each an image of particle `source[slot - first]`; the first `owned` particles are
// this rank's. None by default.
struct ImageSlots {
  std::size_t first = SIZE_MAX;
  std::size_t owned = SIZE_MAX;
  const std::uint32_t* source = nullptr;
  bool image(std::size_t slot) const { return slot >= first; }
  // A slot whose pairs this rank lists: its own particles' and their images'.
  bool lists(std::size_t slot) const { return slot < owned || (slot >= first && source[slot - first] < owned); }
};

template <int D>
class NeighborList {
public:
  using Pair = PairIndices;
  // A pair's tangential history by its ids: what a rebuild carries over, and what a particle
  // takes with it to another rank.
  struct Carried {
    PairKey key;
    Vec<D> displacement;
    Spin<D> rolling{};
    double bond = 0.0;
  };

  // The grid covers [lower, upper]; particles outside are clamped into the border cells
  // (the simulation stops runs whose particles escape long before that matters).
  // cell_size must be at least the largest cut-off plus the skin.
  static constexpr double kMaxCells = 2e8;

  // The thickness of the contact list's skin, as a fraction of the pair list's: thinner means
  // fewer entries that do not touch (the vector pass computes every entry) but more refreshes;
  // 0.1 measured fastest against 0.25 and 0.15, and the same as 0.05.
  static constexpr double kContactSkinFraction = 0.1;

  // bond_reach: how far beyond its cut-off a bonded pair may hold (keep_bonds), σ.
  void configure(const Vec<D>& lower, const Vec<D>& upper, double largest_cutoff, double skin,
                 double bond_reach = 0.0) {
    lower_ = lower;
    skin_ = skin;
    cutoff_ratio_ = largest_cutoff;
    bond_reach_ = bond_reach;
    cell_size_ = largest_cutoff + skin + bond_reach;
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

  // Whether each contact keeps a rolling history beside δ_t (the rolling model's kHistory); set
  // before the first build.
  void keep_rolling_history(bool keep) {
    rolling_ = keep;
    if (!keep) contact_rolling_.clear();
    contact_rolling_.resize(keep ? contact_history_.size() : 0);
  }
  bool keeps_rolling_history() const { return rolling_; }
  // Whether each contact keeps a cohesion model's bond (its kBond); set before the first build.
  void keep_bonds(bool keep) {
    bonds_ = keep;
    if (!keep) contact_bond_.clear();
    contact_bond_.resize(keep ? contact_history_.size() : 0);
  }
  bool keeps_bonds() const { return bonds_; }

  // Follows the particles' own stable removal (`remove[i]` set: slot i goes): the pairs of the
  // removed particles go and the rest are renumbered, histories kept beside them. The lists
  // stay valid supersets of the contacts, so removal costs no rebuild (the outlet removes a
  // particle every few steps). Call before the particles' `remove_flagged`.
  void remove_particles(const std::vector<char>& remove) {
    ++revision_;
    ++contact_revision_;
    if (!valid_) return;
    new_index_.resize(remove.size());
    std::uint32_t kept = 0;
    for (std::size_t i = 0; i < remove.size(); ++i) {
      new_index_[i] = kept;
      if (!remove[i]) {
        reference_[kept] = reference_[i];
        contact_reference_[kept] = contact_reference_[i];
        ++kept;
      }
    }
    reference_.resize(kept);
    contact_reference_.resize(kept);
    constexpr std::uint32_t gone = ~std::uint32_t{0};
    new_entry_.resize(pairs_.size());
    std::size_t out = 0;
    for (std::size_t k = 0; k < pairs_.size(); ++k) {
      const Pair pair = pairs_[k];
      new_entry_[k] = gone;
      if (remove[pair.i] || remove[pair.j]) continue;
      new_entry_[k] = static_cast<std::uint32_t>(out);
      pairs_[out] = {new_index_[pair.i], new_index_[pair.j]};
      keys_[out] = keys_[k];
      ++out;
    }
    pairs_.resize(out);
    keys_.resize(out);
    out = 0;
    for (std::size_t c = 0; c < contact_entry_.size(); ++c) {
      const std::uint32_t entry = new_entry_[contact_entry_[c]];
      if (entry == gone) continue;
      contact_entry_[out] = entry;
      contact_pairs_[out] = pairs_[entry];
      contact_history_[out] = contact_history_[c];
      if (rolling_) contact_rolling_[out] = contact_rolling_[c];
      if (bonds_) contact_bond_[out] = contact_bond_[c];
      ++out;
    }
    contact_entry_.resize(out);
    contact_pairs_.resize(out);
    contact_history_.resize(out);
    if (rolling_) contact_rolling_.resize(out);
    if (bonds_) contact_bond_.resize(out);
  }

  // Rebuilds if needed, else refreshes the contact list if needed; returns true if it rebuilt.
  bool update(const Particles<D>& p, double cutoff_ratio, int threads = 1) {
    if (!needs_rebuild(p, threads)) {
      update_contacts(p, threads);
      return false;
    }
    rebuild(p, cutoff_ratio, threads);
    return true;
  }

  // After insertion, or once a particle has moved more than half the skin.
  // Only the first `owned` particles are looked at: the others are ghosts of another rank's
  // particles, which that rank looks at.
  bool needs_rebuild(const Particles<D>& p, int threads = 1, std::size_t owned = SIZE_MAX) const {
    return !valid_ || moved_more_than(p, reference_, 0.5 * skin_, threads, std::min(owned, p.size()));
  }

  // Histories that particles arriving from another rank bring, for the next rebuild to carry
  // over with this list's own (a pair known here too has the same history: both ranks
  // computed it alike).
  void add_incoming_histories(const std::vector<Carried>& histories) {
    incoming_.insert(incoming_.end(), histories.begin(), histories.end());
  }

  // Makes the contact list anew from the pair list once a particle has moved more than half
  // the contact skin since it was made (call when no rebuild is needed).
  void update_contacts(const Particles<D>& p, int threads = 1) {
    if (!moved_more_than(p, contact_reference_, 0.5 * contact_skin(), threads, p.size())) return;
    previous_entry_.swap(contact_entry_);
    previous_history_.swap(contact_history_);
    previous_rolling_.swap(contact_rolling_);
    previous_bond_.swap(contact_bond_);
    find_contact_entries(p, threads, [](std::size_t) { return false; });
    // The histories carried over by pair-list entry: both lists are in entry order, so each
    // thread merges its share of the new one with the old from where its first entry would be.
    const std::size_t count = contact_entry_.size();
#pragma omp parallel num_threads(threads)
    {
      const auto share = static_cast<std::size_t>(thread_index()), shares = static_cast<std::size_t>(thread_count());
      const std::size_t begin = count * share / shares, end = count * (share + 1) / shares;
      auto old = std::lower_bound(previous_entry_.begin(), previous_entry_.end(),
                                  begin < end ? contact_entry_[begin] : 0u);
      for (std::size_t c = begin; c < end; ++c) {
        while (old != previous_entry_.end() && *old < contact_entry_[c]) ++old;
        const bool kept = old != previous_entry_.end() && *old == contact_entry_[c];
        const auto from = static_cast<std::size_t>(old - previous_entry_.begin());
        contact_history_[c] = kept ? previous_history_[from] : Vec<D>{};
        if (rolling_) contact_rolling_[c] = kept ? previous_rolling_[from] : Spin<D>{};
        if (bonds_) contact_bond_[c] = kept ? previous_bond_[from] : 0.0;
      }
    }
  }

  // The index of the cell holding x, in the grid's storage order: sorting particles by it puts
  // neighbours close together in memory.
  std::int64_t cell_key(const Vec<D>& x) const { return cell_of(x); }

  const std::vector<Pair>& pairs() const { return pairs_; }
  const std::vector<PairKey>& keys() const { return keys_; }
  // The contact list: its entries' particle slots, their histories, their pair-list entries.
  const std::vector<Pair>& contact_pairs() const { return contact_pairs_; }
  std::vector<Vec<D>>& contact_history() { return contact_history_; }
  const std::vector<Vec<D>>& contact_history() const { return contact_history_; }
  // the rolling histories (empty unless keep_rolling_history)
  std::vector<Spin<D>>& contact_rolling() { return contact_rolling_; }
  const std::vector<Spin<D>>& contact_rolling() const { return contact_rolling_; }
  // the bonds (empty unless keep_bonds)
  std::vector<double>& contact_bond() { return contact_bond_; }
  const std::vector<double>& contact_bond() const { return contact_bond_; }
  // A contact with a history to keep: a δ_t, a rolling torque or a bond.
  bool has_history(std::size_t c) const {
    return norm2(contact_history_[c]) > 0.0 || (rolling_ && spin_norm2(contact_rolling_[c]) > 0.0) ||
           (bonds_ && contact_bond_[c] > 0.0);
  }
  Carried carried(std::size_t c) const {
    return {contact_key(c), contact_history_[c], rolling_ ? contact_rolling_[c] : Spin<D>{},
            bonds_ ? contact_bond_[c] : 0.0};
  }
  PairKey contact_key(std::size_t c) const { return keys_[contact_entry_[c]]; }
  std::uint64_t rebuilds() const { return rebuilds_; }
  std::uint64_t contact_refreshes() const { return contact_refreshes_; }
  // Changes whenever the pairs do (a rebuild, a removal's renumbering, a load); the contact
  // revision also when the contact list is made anew.
  std::uint64_t revision() const { return revision_; }
  std::uint64_t contact_revision() const { return contact_revision_; }
  double contact_skin() const { return kContactSkinFraction * skin_; }
  int cell_count() const { return cell_count_total_; }
  double skin() const { return skin_; }

  // Saves or loads the list itself, not just the histories: a resumed run must sum its forces
  // in the same order as the uninterrupted one to be bit-for-bit the same.
  // The histories are saved in pair-list order (zero outside the contact list); a load makes
  // the contact list anew around them, which changes no force.
  template <class Archive>
  void transfer(Archive& archive, const Particles<D>& particles) {
    const std::size_t particle_count = particles.size();
    std::vector<Vec<D>> history;
    std::vector<Spin<D>> rolling;  // empty unless keep_rolling_history
    std::vector<double> bond;      // empty unless keep_bonds
    if constexpr (!Archive::loading) {
      history.assign(pairs_.size(), Vec<D>{});
      for (std::size_t c = 0; c < contact_entry_.size(); ++c) history[contact_entry_[c]] = contact_history_[c];
      if (rolling_) {
        rolling.assign(pairs_.size(), Spin<D>{});
        for (std::size_t c = 0; c < contact_entry_.size(); ++c) rolling[contact_entry_[c]] = contact_rolling_[c];
      }
      if (bonds_) {
        bond.assign(pairs_.size(), 0.0);
        for (std::size_t c = 0; c < contact_entry_.size(); ++c) bond[contact_entry_[c]] = contact_bond_[c];
      }
    }
    archive(pairs_);
    archive(keys_);
    archive(history);
    archive(rolling);
    archive(bond);
    archive(reference_);
    archive.bounded(valid_, 2);
    archive(rebuilds_);
    if constexpr (Archive::loading) {
      ++revision_;
      ++contact_revision_;
      if (keys_.size() != pairs_.size() || history.size() != pairs_.size())
        archive.fail("pair list, keys and histories of different lengths");
      if (rolling.size() != (rolling_ ? pairs_.size() : 0))
        archive.fail(rolling_ ? "no rolling histories, which contact.rolling keeps (saved with another rolling model?)"
                              : "rolling histories, which this contact.rolling does not keep (saved with another rolling model?)");
      if (bond.size() != (bonds_ ? pairs_.size() : 0))
        archive.fail(bonds_ ? "no bonds, which contact.cohesion keeps (saved with another cohesion model?)"
                            : "bonds, which this contact.cohesion does not keep (saved with another cohesion model?)");
      if (valid_ && reference_.size() != particle_count) archive.fail("neighbour reference positions do not match the particles");
      // A list waiting for its rebuild (particles were added since, and a periodic container's
      // images dropped) may name slots that are gone: its next step reads only its histories.
      if (valid_)
        for (const Pair& pair : pairs_)
          if (pair.i >= particle_count || pair.j >= particle_count) archive.fail("a pair of particles that do not exist");
      // Every entry with a history joins, near or not: none is lost.
      auto with_history = [&](std::size_t k) {
        return norm2(history[k]) > 0.0 || (rolling_ && spin_norm2(rolling[k]) > 0.0) || (bonds_ && bond[k] > 0.0);
      };
      find_contact_entries<true>(particles, 1, with_history, valid_);
      for (std::size_t c = 0; c < contact_entry_.size(); ++c) {
        contact_history_[c] = history[contact_entry_[c]];
        if (rolling_) contact_rolling_[c] = rolling[contact_entry_[c]];
        if (bonds_) contact_bond_[c] = bond[contact_entry_[c]];
      }
    }
  }

  // Looks up the stored δ_t of a pair of ids (zero if none); for tests and measurements.
  Vec<D> history_of(ParticleId a, ParticleId b) const {
    const PairKey key{std::min(a, b), std::max(a, b)};
    for (std::size_t c = 0; c < contact_entry_.size(); ++c)
      if (contact_key(c) == key) return a < b ? contact_history_[c] : -contact_history_[c];
    return {};
  }

private:
  bool moved_more_than(const Particles<D>& p, const std::vector<Vec<D>>& reference, double distance, int threads,
                       std::size_t n) const {
    double largest = 0.0;  // a reduction without an early exit, so that it vectorises
    if (threads == 1) {  // no OpenMP team (in_parallel says why)
      for (std::size_t i = 0; i < n; ++i) largest = std::max(largest, norm2(p.position[i] - reference[i]));
    } else {
#pragma omp parallel for num_threads(threads) schedule(static) reduction(max : largest)
      for (std::size_t i = 0; i < n; ++i) largest = std::max(largest, norm2(p.position[i] - reference[i]));
    }
    return largest > distance * distance;
  }

  // The contact list anew (histories left for the caller): the pair-list entries within their
  // cut-off plus the contact skin, or that `also(entry)` asks for, in entry order.
  // (`near = false`: only those `also` asks for, the slots not read.)
  template <bool kMayBeFar = false, class Also>
  void find_contact_entries(const Particles<D>& p, int threads, Also&& also, bool near = true) {
    const double thin = contact_skin();
    select_in_order(pairs_.size(), threads, thread_entries_, contact_entry_, [&](std::size_t k) {
      if constexpr (kMayBeFar)
        if (!near) return static_cast<int>(also(k));
      const auto [i, j] = pairs_[k];
      const double reach = cutoff_ratio_ * 0.5 * (p.diameter[i] + p.diameter[j]) + thin + bond_reach_;
      return (norm2(p.position[j] - p.position[i]) < reach * reach) | also(k);
    });
    contact_pairs_.resize(contact_entry_.size());
    contact_history_.resize(contact_entry_.size());
    if (rolling_) contact_rolling_.resize(contact_entry_.size());
    if (bonds_) contact_bond_.resize(contact_entry_.size());
    for (std::size_t c = 0; c < contact_entry_.size(); ++c) contact_pairs_[c] = pairs_[contact_entry_[c]];
    contact_reference_ = p.position;
    ++contact_revision_;
    ++contact_refreshes_;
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
  // Only pairs with one of the first `owned` particles are listed: the others are ghosts, and
  // a pair of two ghosts is another rank's. With periodic images, also the pairs of an image of
  // an owned particle; a pair across the seam is listed once, as the particle of lower id with
  // the image of the other (its force on the image goes to that image's particle).
  void rebuild(const Particles<D>& p, double cutoff_ratio, int threads = 1, std::size_t owned = SIZE_MAX,
               const ImageSlots& images = {}) {
    // Keep the live histories (and those brought by arriving particles), bucketed by their
    // lower id (a counting sort: linear, where a comparison sort of every contact at every
    // rebuild was a fifth of the rebuild's time).
    std::size_t live = incoming_.size();
    ParticleId largest_id = 0;
    for (const Carried& c : incoming_) largest_id = std::max(largest_id, c.key.lo);
    for (std::size_t c = 0; c < contact_history_.size(); ++c)
      if (has_history(c)) {
        ++live;
        largest_id = std::max(largest_id, contact_key(c).lo);
      }
    bucket_start_.assign(live ? largest_id + 2 : 1, 0);
    for (std::size_t c = 0; c < contact_history_.size(); ++c)
      if (has_history(c)) ++bucket_start_[contact_key(c).lo + 1];
    for (const Carried& c : incoming_) ++bucket_start_[c.key.lo + 1];
    for (std::size_t b = 1; b < bucket_start_.size(); ++b) bucket_start_[b] += bucket_start_[b - 1];
    carried_.resize(live);
    fill_buckets_.assign(bucket_start_.begin(), bucket_start_.end());
    for (std::size_t c = 0; c < contact_history_.size(); ++c)
      if (has_history(c)) carried_[fill_buckets_[contact_key(c).lo]++] = carried(c);
    for (const Carried& c : incoming_) carried_[fill_buckets_[c.key.lo]++] = c;
    incoming_.clear();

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

    const bool periodic = images.source != nullptr;
    const std::size_t listing = periodic ? n : std::min(owned, n);
    // The members' positions and diameters in cell order: a row of three cells of the stencil
    // is then one contiguous range, searched without a branch per member.
    member_places_.resize(n);
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::size_t m = 0; m < n; ++m) {
      const std::uint32_t j = cell_members_[m];
      member_places_[m] = {p.position[j], p.diameter[j]};
    }
    if (periodic) {
      list_periodic_pairs(p, cutoff_ratio, threads, listing, images);
    } else {
      collect_in_order(listing, threads, thread_pairs_, pairs_, [&](std::size_t i, std::vector<Pair>& mine) {
        const bool i_fixed = p.fixed[i];
        const Vec<D> x = p.position[i];
        const double diameter = p.diameter[i];
        MemberRange rows[kStencilRows];
        const int row_count = stencil_rows(particle_cell_[i], rows);
        std::size_t candidates = 0;
        for (int r = 0; r < row_count; ++r) candidates += static_cast<std::size_t>(rows[r].end - rows[r].first);
        // One resize before the search and one after, not two per row.
        std::size_t kept = mine.size();
        mine.resize(kept + candidates);
        Pair* const found = mine.data();
        for (int r = 0; r < row_count; ++r)
          for (int m = rows[r].first; m < rows[r].end; ++m) {
            const std::uint32_t j = cell_members_[m];
            const MemberPlace& place = member_places_[m];
            const double reach = listing_reach(cutoff_ratio, diameter, place.diameter);
            found[kept] = {static_cast<std::uint32_t>(i), j};
            // found from the lower slot; two fixed particles exert no force on each other
            kept += (j > i) & !(norm2(place.position - x) >= reach * reach) & !(i_fixed && p.fixed[j]);
          }
        mine.resize(kept);
      });
    }

    keys_.resize(pairs_.size());
    const std::size_t pair_count = pairs_.size();
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::size_t k = 0; k < pair_count; ++k) {  // each pair as (lower id, higher id)
      Pair& pair = pairs_[k];
      if (p.id[pair.i] > p.id[pair.j]) std::swap(pair.i, pair.j);
      keys_[k] = {p.id[pair.i], p.id[pair.j]};
    }
    cutoff_ratio_ = cutoff_ratio;
    find_contact_entries(p, threads, [](std::size_t) { return false; });
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::size_t c = 0; c < contact_entry_.size(); ++c) {
      const auto [i, j] = contact_pairs_[c];
      const PairKey key = contact_key(c);
      contact_history_[c] = {};
      if (rolling_) contact_rolling_[c] = {};
      if (bonds_) contact_bond_[c] = 0.0;
      // Only a pair inside its cut-off (or a bond's reach) can have a history (it is deleted
      // beyond): the others need no search.
      const double reach = cutoff_ratio * 0.5 * (p.diameter[i] + p.diameter[j]) + bond_reach_;
      if (key.lo + 1 >= bucket_start_.size() || norm2(p.position[j] - p.position[i]) >= reach * reach) continue;
      for (std::uint32_t e = bucket_start_[key.lo]; e < bucket_start_[key.lo + 1]; ++e)
        if (carried_[e].key.hi == key.hi) {
          contact_history_[c] = carried_[e].displacement;
          if (rolling_) contact_rolling_[c] = carried_[e].rolling;
          if (bonds_) contact_bond_[c] = carried_[e].bond;
        }
    }
    reference_ = p.position;
    valid_ = true;
    ++rebuilds_;
    ++revision_;
  }

private:
  struct MemberPlace {
    Vec<D> position;
    double diameter;
  };

  // With periodic images: a pair across the seam is listed once, as the particle of lower id
  // with the image of the other.
  void list_periodic_pairs(const Particles<D>& p, double cutoff_ratio, int threads, std::size_t listing,
                           const ImageSlots& images) {
    collect_in_order(listing, threads, thread_pairs_, pairs_, [&](std::size_t i, std::vector<Pair>& mine) {
      if (!images.lists(i)) return;
      const bool i_fixed = p.fixed[i];
      MemberRange rows[kStencilRows];
      const int row_count = stencil_rows(particle_cell_[i], rows);
      for (int r = 0; r < row_count; ++r)
        for (int m = rows[r].first; m < rows[r].end; ++m) {
          const std::uint32_t j = cell_members_[m];
          if (j <= i && images.lists(j)) continue;  // found from j
          const MemberPlace& place = member_places_[m];
          const double reach = listing_reach(cutoff_ratio, p.diameter[i], place.diameter);
          if (norm2(place.position - p.position[i]) >= reach * reach) continue;
          if (i_fixed && p.fixed[j]) continue;  // neither can move: no force of theirs acts
          const bool i_lower = p.id[i] < p.id[j];
          if (images.image(i_lower ? i : j)) continue;  // listed as the other's image
          mine.push_back(i_lower ? Pair{static_cast<std::uint32_t>(i), j} : Pair{j, static_cast<std::uint32_t>(i)});
        }
    });
  }

  // A pair is listed closer than this: its cut-off, the skin and a bond's reach.
  double listing_reach(double cutoff_ratio, double diameter_i, double diameter_j) const {
    return cutoff_ratio * 0.5 * (diameter_i + diameter_j) + skin_ + bond_reach_;
  }

  // The stencil of a cell as its rows of (up to) three cells along x, each a range of
  // cell_members_, in the order z, y, x from the lowest; returns how many.
  struct MemberRange {
    int first, end;
  };
  static constexpr int kStencilRows = D == 3 ? 9 : 3;
  int stencil_rows(int cell, MemberRange* rows) const {
    const int x = cell % cells_[0];
    const int lo = std::max(x - 1, 0) - x, hi = std::min(x + 1, cells_[0] - 1) - x;
    const int y = (cell / cells_[0]) % cells_[1];
    const int z = D == 3 ? cell / (cells_[0] * cells_[1]) : 0;
    int count = 0;
    for (int dz = (D == 3 ? -1 : 0); dz <= (D == 3 ? 1 : 0); ++dz) {
      if (z + dz < 0 || z + dz >= cells_[2]) continue;
      for (int dy = -1; dy <= 1; ++dy) {
        if (y + dy < 0 || y + dy >= cells_[1]) continue;
        const int row = cell + (dz * cells_[1] + dy) * cells_[0];
        rows[count++] = {cell_start_[row + lo], cell_start_[row + hi + 1]};
      }
    }
    return count;
  }

  Vec<D> lower_{};
  int cells_[3] = {1, 1, 1};
  int cell_count_total_ = 1;
  double cell_size_ = 1.0;
  double skin_ = 0.3;
  bool valid_ = false;
  std::uint64_t rebuilds_ = 0;
  std::uint64_t revision_ = 0;

  double cutoff_ratio_ = 1.0;
  double bond_reach_ = 0.0;
  std::uint64_t contact_refreshes_ = 0;
  std::uint64_t contact_revision_ = 0;

  std::vector<Pair> pairs_;
  std::vector<PairKey> keys_;
  std::vector<Vec<D>> reference_;
  // the contact list: pair-list entries, their slots and histories; where it was made
  std::vector<std::uint32_t> contact_entry_;
  std::vector<Pair> contact_pairs_;
  std::vector<Vec<D>> contact_history_;
  bool rolling_ = false;
  std::vector<Spin<D>> contact_rolling_;
  bool bonds_ = false;
  std::vector<double> contact_bond_;
  std::vector<Vec<D>> contact_reference_;
  // scratch kept between rebuilds to avoid reallocation
  std::vector<Carried> carried_, incoming_;
  std::vector<std::uint32_t> bucket_start_, fill_buckets_;  // carried_ by lower id
  std::vector<int> cell_start_, fill_, particle_cell_;
  std::vector<std::uint32_t> cell_members_, new_index_, new_entry_, previous_entry_;
  std::vector<MemberPlace> member_places_;  // cell_members_'s positions and diameters
  std::vector<Vec<D>> previous_history_;
  std::vector<Spin<D>> previous_rolling_;
  std::vector<double> previous_bond_;
  std::vector<std::vector<Pair>> thread_pairs_;
  std::vector<std::vector<std::uint32_t>> thread_entries_;
};

}  // namespace hopperdem
