#pragma once
// The engine's particles spread over MPI ranks: horizontal slabs stacked along the vertical
// (the hopper's axis), one per rank, each rank owning the particles whose centre lies in its
// slab. A rank holds its own particles first and after them ghosts, copies of the particles of
// the slabs below and above within one reach (the largest cut-off plus the skin) of its
// boundaries. A pair that straddles a boundary is computed on both ranks, each keeping the
// force on its own particle ("newton off", as LIGGGHTS insists): both compute it from the
// same numbers, so both keep the same tangential history and nothing is sent back.
//
// Between neighbour-list rebuilds the ghosts are the same particles; each step sends their new
// positions and velocities. At a rebuild (every rank at once) the slabs may be re-cut to even
// out the particle counts, particles that left their slab go to the new owner with their wall
// histories and their pair histories, and the ghosts are found anew. A particle moves less
// than half the skin between rebuilds, so every pair the list can need is within the reach.
//
// A periodic container's images are ghosts too, the rank's own: after the other ranks' ghosts,
// a copy of each particle (owned or ghost) within the reach of a periodic boundary, moved by
// the period to just beyond the other side (and to the corner beyond two). A pair across the
// seam is listed once, between the particle of lower id and the image of the other (never
// between two images: NeighborList::rebuild), and the force the pass adds to an image is added
// to its particle after the pass, so the pair's forces are equal and opposite to the bit. An
// image of another rank's particle is, like its ghost, computed for this rank's particles only.
//
// The slabs are balanced by work counted, not timed: a particle's own cost plus a share for
// each contact-list entry it is in. Timing would balance better on a busy machine, but the
// cuts decide which pairs a rank computes from ghosts, and so the rounding: counted work keeps a
// run on given ranks and threads bit-identical from one invocation to the next.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include "hopperdem/geometry/periodic.hpp"
#include "hopperdem/neighbor/neighbor_list.hpp"
#include "hopperdem/parallel/communicator.hpp"
#include "hopperdem/particles/particles.hpp"

namespace hopperdem {

// How the slabs were last cut, how even they are and what travels between them (for
// timeseries.csv, summary.json and docs/scaling.md). Counts are this rank's.
struct DomainBalance {
  double imbalance = 1.0;  // largest work of a rank over the mean, at the last rebuild
  std::uint64_t recuts = 0;
  std::uint64_t migrated = 0;        // particles sent to another rank at rebuilds, in all
  std::uint64_t bytes_sent = 0;      // ghosts, their updates and migrating particles, in all
  std::size_t ghosts = 0;            // held now
};

template <int D>
class Domain {
public:
  // The slabs divide [bottom, top] evenly to begin with (rank 0 also takes everything below,
  // the last rank everything above); `reach` is the ghost layer's thickness and the thinnest
  // slab allowed; a re-cut happens at a rebuild once the imbalance exceeds `recut_above`.
  Domain(const Communicator& comm, double bottom, double top, double reach, double recut_above,
         const Periodicity<D>& periodic = {})
      : comm_(comm), reach_(reach), recut_above_(recut_above), periodic_(periodic) {
    const int ranks = comm.size();
    for (int r = 1; r < ranks; ++r) cuts_.push_back(bottom + (top - bottom) * r / ranks);
    enforce_thickness();
  }

  bool active() const { return comm_.parallel(); }
  // Whether the rank holds ghosts at all: other ranks' particles or periodic images.
  bool holds_ghosts() const { return active() || periodic_.any(); }
  const Periodicity<D>& periodic() const { return periodic_; }
  const Communicator& comm() const { return comm_; }
  const std::vector<double>& cuts() const { return cuts_; }
  const DomainBalance& balance() const { return balance_; }
  int owner_of(double height) const {
    return static_cast<int>(std::upper_bound(cuts_.begin(), cuts_.end(), height) - cuts_.begin());
  }
  bool owns(const Vec<D>& x) const { return owner_of(x[D - 1]) == comm_.rank(); }
  // The particles this rank owns: slots [0, owned()); the other ranks' ghosts after them, then
  // the periodic images from slot first_image().
  std::size_t owned(const Particles<D>& p) const { return p.size() - balance_.ghosts - image_source_.size(); }
  std::size_t first_image(const Particles<D>& p) const { return p.size() - image_source_.size(); }
  // The images' slots and particles, for the neighbour list's rebuild.
  ImageSlots images(const Particles<D>& p) const { return {first_image(p), owned(p), image_source_.data()}; }

  // Drops the ghosts and images (before particles are added between steps, and at a rebuild,
  // which finds them anew).
  void drop_ghosts(Particles<D>& p) {
    const std::size_t held = balance_.ghosts + image_source_.size();
    if (held == 0) return;
    std::vector<char> ghost(p.size(), 0);
    std::fill(ghost.end() - static_cast<std::ptrdiff_t>(held), ghost.end(), 1);
    p.remove_flagged(ghost);
    balance_.ghosts = 0;
    image_source_.clear();
    image_shift_.clear();
    send_below_.clear();
    send_above_.clear();
  }

  // At a rebuild, before the ghosts are found: every owned particle back inside the period
  // along each periodic axis, its image count following.
  void wrap(Particles<D>& p) const {
    if (!periodic_.any()) return;
    for (std::size_t i = 0; i < owned(p); ++i) periodic_.wrap(p.position[i], p.image[i]);
  }

  // After the pair pass: the forces and torques on each image of this rank's particles added
  // to the particle, in image order.
  void add_image_forces(Particles<D>& p) const {
    const std::size_t first = first_image(p), mine = owned(p);
    for (std::size_t k = 0; k < image_source_.size(); ++k) {
      const std::uint32_t i = image_source_[k];
      if (i >= mine) continue;  // another rank's particle, or removed since the rebuild
      p.force[i] += p.force[first + k];
      p.torque[i] += p.torque[first + k];
    }
  }

  // Saves or loads the images (a one-rank checkpoint holds the particles as they lie, images
  // included, with the pair list that names their slots).
  template <class Archive>
  void transfer_images(Archive& archive, const Particles<D>& p) {
    archive(image_source_);
    archive(image_shift_);
    if constexpr (Archive::loading) {
      if (image_shift_.size() != image_source_.size() || image_source_.size() > p.size())
        archive.fail("periodic images that do not match the particles");
      for (const std::uint32_t i : image_source_)
        if (i != kRemoved && i >= first_image(p)) archive.fail("a periodic image of a particle that does not exist");
    }
  }

  // At a rebuild: the slabs re-cut if uneven, particles moved to their owners with their
  // histories (handed to `list` for its rebuild), and nothing but owned particles left.
  // `sort` then orders them; build_ghosts adds the ghosts.
  void redistribute(Particles<D>& p, NeighborList<D>& list) {
    const std::vector<double> work = work_of_owned(p, list);
    drop_ghosts(p);
    recut_if_uneven(p, work);
    const int ranks = comm_.size();
    std::vector<Bytes> outgoing(ranks);
    std::vector<char> leaving(p.size(), 0);
    std::vector<int> destination(p.size(), comm_.rank());
    for (std::size_t i = 0; i < p.size(); ++i) {
      destination[i] = owner_of(p.position[i][D - 1]);
      leaving[i] = destination[i] != comm_.rank();
    }
    // The particles, then their live pair histories (a pair may travel twice: the copies agree).
    // The list still names the slots from before the ghosts and images were dropped (a ghost's
    // or an image's is past the end, or since taken by a particle inserted between steps), so a
    // history goes with the particles its id key names.
    std::vector<std::vector<Record>> records(ranks);
    std::vector<std::pair<ParticleId, int>> leaving_ids;
    for (std::size_t i = 0; i < p.size(); ++i)
      if (leaving[i]) {
        records[destination[i]].push_back(p.record(i));
        leaving_ids.emplace_back(p.id[i], destination[i]);
      }
    std::sort(leaving_ids.begin(), leaving_ids.end());
    std::vector<std::vector<typename NeighborList<D>::Carried>> histories(ranks);
    for (std::size_t c = 0; c < list.contact_pairs().size(); ++c) {
      if (!list.has_history(c)) continue;
      const PairKey key = list.contact_key(c);
      for (const ParticleId id : {key.lo, key.hi}) {
        const auto it = std::lower_bound(leaving_ids.begin(), leaving_ids.end(), std::pair<ParticleId, int>{id, -1});
        if (it != leaving_ids.end() && it->first == id) histories[it->second].push_back(list.carried(c));
      }
    }
    for (int r = 0; r < ranks; ++r) {
      const std::uint64_t count = records[r].size();
      append_records(outgoing[r], &count, 1);
      append_records(outgoing[r], records[r]);
      append_records(outgoing[r], histories[r]);
      if (r != comm_.rank()) {
        balance_.migrated += count;
        balance_.bytes_sent += outgoing[r].size();
      }
    }
    p.remove_flagged(leaving);
    const std::vector<Bytes> incoming = comm_.all_to_all(outgoing);
    for (int r = 0; r < ranks; ++r) {
      const Bytes& in = incoming[r];
      if (in.empty()) continue;
      std::uint64_t count = 0;
      std::memcpy(&count, in.data(), sizeof count);
      const auto* first = in.data() + sizeof count;
      const Bytes arriving(first, first + count * sizeof(Record));
      for (const Record& record : read_records<Record>(arriving)) p.add(record);
      const Bytes brought(first + count * sizeof(Record), in.data() + in.size());
      list.add_incoming_histories(read_records<typename NeighborList<D>::Carried>(brought));
    }
  }

  // The ghosts anew: this rank's particles within the reach of each boundary go to the rank
  // across it; theirs arrive, those from below first.
  void build_ghosts(Particles<D>& p) {
    if (active()) exchange_ghosts(p);
    build_images(p);
  }

  // Every step between rebuilds: the ghosts' positions and velocities as their owners have
  // them now, then the images' as their particles'.
  void update_ghosts(Particles<D>& p) {
    if (active()) update_exchanged_ghosts(p);
    const std::size_t first = first_image(p);
    for (std::size_t k = 0; k < image_source_.size(); ++k) {
      const std::uint32_t i = image_source_[k];
      if (i == kRemoved) {
        p.position[first + k][D - 1] = kTombstoneHeight;
        continue;
      }
      p.position[first + k] = p.position[i] + image_shift_[k];
      p.velocity[first + k] = p.velocity[i];
      p.angular_velocity[first + k] = p.angular_velocity[i];
    }
  }

private:
  // The other ranks' ghosts anew (build_ghosts).
  void exchange_ghosts(Particles<D>& p) {
    send_below_.clear();
    send_above_.clear();
    const int rank = comm_.rank();
    const double low = rank > 0 ? cuts_[rank - 1] : -kInfinity, high = rank + 1 < comm_.size() ? cuts_[rank] : kInfinity;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double h = p.position[i][D - 1];
      if (h < low + reach_) send_below_.push_back(static_cast<std::uint32_t>(i));
      if (h >= high - reach_) send_above_.push_back(static_cast<std::uint32_t>(i));
    }
    Bytes to_below, to_above, from_below, from_above;
    for (const auto& [list, out] : {std::pair{&send_below_, &to_below}, std::pair{&send_above_, &to_above}})
      for (const std::uint32_t i : *list) {
        const Record record = p.record(i);
        append_records(*out, &record, 1);
      }
    comm_.exchange(below(), to_below, from_below, above(), to_above, from_above);
    balance_.bytes_sent += to_below.size() + to_above.size();
    const std::size_t owned = p.size();
    for (const Bytes* in : {&from_below, &from_above})
      for (const Record& record : read_records<Record>(*in)) p.add(record);
    balance_.ghosts = p.size() - owned;
  }

  // The images anew, after the ghosts (build_ghosts): of every particle held, within the reach
  // of a periodic boundary, moved by the period to just beyond the other one; of a particle
  // near two boundaries also the one across the corner.
  void build_images(Particles<D>& p) {
    if (!periodic_.any()) return;
    const std::size_t held = p.size();
    for (std::size_t i = 0; i < held; ++i) {
      // each periodic axis's choice: stay (0), or move by +period (1) or -period (2)
      std::array<int, 2> moves{};
      int count[2] = {1, 1};
      for (int k = 0; k < D - 1; ++k) {
        if (!periodic_.along[k]) continue;
        const double x = p.position[i][k];
        if (x < periodic_.lower[k] + reach_) moves[k] |= 1;
        if (x >= periodic_.lower[k] + periodic_.period[k] - reach_) moves[k] |= 2;
        count[k] = 3;
      }
      for (int a = 0; a < count[0]; ++a)
        for (int b = 0; b < count[1]; ++b) {
          if ((a == 0 && b == 0) || (a && !(moves[0] & a)) || (b && !(moves[1] & b))) continue;
          Vec<D> shift{};
          const int choice[2] = {a, b};
          for (int k = 0; k < D - 1; ++k)
            if (choice[k]) shift[k] = choice[k] == 1 ? periodic_.period[k] : -periodic_.period[k];
          image_source_.push_back(static_cast<std::uint32_t>(i));
          image_shift_.push_back(shift);
        }
    }
    for (std::size_t k = 0; k < image_source_.size(); ++k) {
      typename Particles<D>::Record record = p.record(image_source_[k]);
      record.position += image_shift_[k];
      p.add(record);
    }
  }

  // The other ranks' ghosts' positions and velocities (update_ghosts). A particle its owner
  // removed comes as a tombstone far below everything: it touches nothing until the next
  // rebuild drops it.
  void update_exchanged_ghosts(Particles<D>& p) {
    Bytes to_below, to_above, from_below, from_above;
    for (const auto& [list, out] : {std::pair{&send_below_, &to_below}, std::pair{&send_above_, &to_above}})
      for (const std::uint32_t i : *list) {
        Motion m{};
        if (i == kRemoved) {
          m.position[D - 1] = kTombstoneHeight;
        } else {
          m.position = p.position[i];
          m.velocity = p.velocity[i];
          m.angular_velocity = p.angular_velocity[i];
        }
        append_records(*out, &m, 1);
      }
    comm_.exchange(below(), to_below, from_below, above(), to_above, from_above);
    balance_.bytes_sent += to_below.size() + to_above.size();
    std::size_t slot = owned(p);
    for (const Bytes* in : {&from_below, &from_above})
      for (const Motion& m : read_records<Motion>(*in)) {
        p.position[slot] = m.position;
        p.velocity[slot] = m.velocity;
        p.angular_velocity[slot] = m.angular_velocity;
        ++slot;
      }
  }

public:
  // Before the particles' own removal (`remove[i]` set: slot i goes; ghosts are never removed
  // here): the ghost lists follow the renumbering, and a removed particle becomes a tombstone.
  void on_removal(const std::vector<char>& remove) {
    std::vector<std::uint32_t> new_index(remove.size());
    std::uint32_t kept = 0;
    for (std::size_t i = 0; i < remove.size(); ++i) {
      new_index[i] = remove[i] ? kRemoved : kept;
      kept += remove[i] ? 0 : 1;
    }
    for (auto* list : {&send_below_, &send_above_, &image_source_})
      for (auto& i : *list)
        if (i != kRemoved) i = new_index[i];
  }

  // For checkpoints: the balance's counters, summed over the ranks and restored on rank 0 (the
  // summary sums them again). Collective.
  template <class Archive>
  void transfer_counters(Archive& archive) {
    std::uint64_t migrated = comm_.sum(balance_.migrated), bytes_sent = comm_.sum(balance_.bytes_sent);
    archive(balance_.imbalance);
    archive(balance_.recuts);
    archive(migrated);
    archive(bytes_sent);
    if constexpr (Archive::loading) {
      balance_.migrated = comm_.rank() == 0 ? migrated : 0;
      balance_.bytes_sent = comm_.rank() == 0 ? bytes_sent : 0;
    }
  }

private:
  static constexpr double kInfinity = std::numeric_limits<double>::infinity();
  static constexpr std::uint32_t kRemoved = ~std::uint32_t{0};
  static constexpr double kTombstoneHeight = -1e12;
  static constexpr double kEntryWork = 0.25;

  using Record = typename Particles<D>::Record;
  struct Motion {
    Vec<D> position{}, velocity{};
    Spin<D> angular_velocity{};
  };

  int below() const { return comm_.rank() > 0 ? comm_.rank() - 1 : -1; }
  int above() const { return comm_.rank() + 1 < comm_.size() ? comm_.rank() + 1 : -1; }

  // No slab thinner than the reach, so that ghosts come only from the slabs beside.
  void enforce_thickness() {
    for (std::size_t k = 1; k < cuts_.size(); ++k) cuts_[k] = std::max(cuts_[k], cuts_[k - 1] + reach_);
  }

  // The work of each particle this rank owns, in units of a particle's own cost (its walls,
  // integration and share of the list rebuild): 1, plus kEntryWork for each contact-list entry
  // it is in. On the paper's 3D hopper the pair pass takes 60 % of the step and a particle in
  // the bed is in about 8 entries (1 + 8 kEntryWork = 3 units, 2 of them pairs); one falling
  // onto the bed is in none. The list's slots are those of the last step: if particles were
  // inserted since, a few counts are another particle's, which evens out at the next re-cut.
  std::vector<double> work_of_owned(const Particles<D>& p, const NeighborList<D>& list) const {
    std::vector<double> work(owned(p), 1.0);
    for (const auto& pair : list.contact_pairs())
      for (const std::uint32_t slot : {pair.i, pair.j})
        if (slot < work.size()) work[slot] += kEntryWork;
    return work;
  }

  // Even work: the cuts at the quantiles of all particles' heights weighted by their work (a
  // histogram of bins a quarter of the reach high, summed over the ranks: the same cuts on
  // every rank).
  void recut_if_uneven(const Particles<D>& p, const std::vector<double>& work) {
    double mine = 0;
    for (const double w : work) mine += w;
    const double total = comm_.sum(mine), largest = comm_.max(mine);
    const double mean = total / comm_.size();
    balance_.imbalance = mean > 0 ? largest / mean : 1.0;
    if (balance_.imbalance <= recut_above_ || total == 0) return;
    double low = kInfinity, high = -kInfinity;
    for (const auto& x : p.position) {
      low = std::min(low, x[D - 1]);
      high = std::max(high, x[D - 1]);
    }
    low = -comm_.max(-low);
    high = comm_.max(high);
    const double bin = 0.25 * reach_;
    const auto bins = static_cast<std::size_t>(std::min(1e6, std::floor((high - low) / bin) + 1));
    std::vector<double> histogram(bins, 0.0);
    for (std::size_t i = 0; i < p.size(); ++i)
      histogram[std::min(bins - 1, static_cast<std::size_t>((p.position[i][D - 1] - low) / bin))] += work[i];
    comm_.sum_in_place(histogram);
    const int ranks = comm_.size();
    double below_cut = 0;
    std::size_t b = 0;
    for (int r = 1; r < ranks; ++r) {
      const double wanted = total * r / ranks;
      while (b < bins && below_cut + histogram[b] <= wanted) below_cut += histogram[b++];
      cuts_[r - 1] = low + bin * static_cast<double>(b);
    }
    enforce_thickness();
    ++balance_.recuts;
  }

  const Communicator& comm_;
  double reach_, recut_above_;
  Periodicity<D> periodic_;
  std::vector<double> cuts_;
  std::vector<std::uint32_t> send_below_, send_above_;  // slots of this rank's particles
  // each periodic image's particle (kRemoved once it was removed) and how far it is moved
  std::vector<std::uint32_t> image_source_;
  std::vector<Vec<D>> image_shift_;
  DomainBalance balance_;
};

}  // namespace hopperdem
