// The engine's state: its checkpoint (spread over the ranks or not), the run's health and the
// observers.
#include "hopperdem/sim/engine.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "hopperdem/errors.hpp"

namespace hopperdem {

namespace {

// One rank's part of a spread checkpoint: records of one kind, as their bytes.
template <class T>
std::vector<T> records_of(io::ArchiveReader& archive) {
  Bytes part;
  archive(part);
  if (part.size() % sizeof(T) != 0) archive.fail("a rank's part of the particles or histories cut short");
  return read_records<T>(part);
}

}  // namespace

// Every member that carries the run from one step to the next, once, for save and restore;
// the rest (thread buffers, contact records) is scratch rebuilt by the next step.
//
// One rank saves its particles as they lie and the pair list itself: the resumed run sums its
// forces in the same order and goes on bit for bit. Over MPI ranks the state is saved "spread":
// every rank's particles and live pair histories gathered on rank 0 (the file's writer), the
// counters summed; a load on any number of ranks (one included) keeps the particles of its
// slabs and rebuilds its list around the histories, which changes the sums by rounding only.
// A one-rank checkpoint loaded over ranks is spread the same way.
template <int D>
template <class Archive>
void Engine<D>::transfer(Archive& archive) {
  const Communicator& comm = domain_.comm();
  std::uint32_t spread = domain_.active() ? 1 : 0;
  archive.bounded(spread, 2);
  archive(time_);
  archive(step_count_);
  if constexpr (Archive::loading) {
    archive(counters_);
    archive(damping_limited_total_);
    if (comm.rank() != 0) {  // the sums of every rank: rank 0 holds them
      counters_ = {};
      damping_limited_total_ = 0;
    }
  } else {
    ContactCounters counters = global_counters();
    std::uint64_t damping_limited_total = global_damping_limited_total();
    archive(counters);
    archive(damping_limited_total);
  }
  archive(stage_times_);  // rank 0's
  domain_.transfer_counters(archive);
  std::vector<char> active;  // the gate's state
  for (const auto& patch : container_.patches) active.push_back(patch.active);
  archive(active);
  archive(gate_velocity_);  // a sliding gate's
  archive(gate_moved_);
  archive(gate_travel_left_);
  archive(wall_travel_since_rebuild_);
  if constexpr (Archive::loading) {
    if (active.size() != container_.patches.size()) archive.fail("wall patches of another container");
    for (std::size_t w = 0; w < active.size(); ++w) container_.patches[w].active = active[w] != 0;
    if (gate_travel_left_ > 0.0 || norm2(gate_moved_) > 0.0) {  // the container was built with the gate shut
      give_gate_velocity();
      place_gate();
    }
    if (!motions_.empty()) place_moving_walls(time_);  // and the moving walls at their start
  }
  if (!spread) {
    particles_.transfer(archive);
    domain_.transfer_images(archive, particles_);
    neighbors_.transfer(archive, particles_);
    if constexpr (Archive::loading)
      if (domain_.active()) {  // a one-rank checkpoint spread over ranks: its images are found anew
        domain_.drop_ghosts(particles_);
        restart_spread(live_histories());
      }
  } else if constexpr (Archive::loading) {
    // Part by part, this rank keeps what is its own: the particles of its slab and the
    // histories of their pairs.
    using Record = typename Particles<D>::Record;
    using Carried = typename NeighborList<D>::Carried;
    std::uint64_t parts = 0;
    archive(parts);
    for (std::uint64_t k = 0; k < parts; ++k)
      for (const Record& record : records_of<Record>(archive))
        if (domain_.owns(record.position)) particles_.add(record);
    std::vector<ParticleId> mine = particles_.id;
    std::sort(mine.begin(), mine.end());
    auto is_mine = [&](ParticleId id) { return std::binary_search(mine.begin(), mine.end(), id); };
    std::vector<Carried> histories;
    for (std::uint64_t k = 0; k < parts; ++k)
      for (const Carried& carried : records_of<Carried>(archive))
        if (is_mine(carried.key.lo) || is_mine(carried.key.hi)) histories.push_back(carried);
    restart_spread(histories);
  } else {
    // Rank by rank, each rank's particles, then each rank's live histories: rank 0 streams
    // them into the file and never holds more than its own and one other rank's.
    const std::uint64_t parts = static_cast<std::uint64_t>(comm.size());
    archive(parts);
    auto save = [&](const Bytes& part) { archive(part); };
    Bytes mine;
    for (std::size_t i = 0; i < owned(); ++i) {
      const typename Particles<D>::Record record = particles_.record(i);
      append_records(mine, &record, 1);
    }
    comm.gather_in_turn(mine, save);
    mine.clear();
    append_records(mine, live_histories());
    comm.gather_in_turn(mine, save);
  }
  if constexpr (Archive::loading) {
    const auto patches = static_cast<int>(container_.patches.size());
    for (const auto& history : particles_.wall_history)
      for (auto patch : history.patch)
        if (patch < -1 || patch >= patches) archive.fail("a wall history on a patch that does not exist");
  }
}

// The contact list's histories that are not zero, by their id keys.
template <int D>
std::vector<typename NeighborList<D>::Carried> Engine<D>::live_histories() const {
  std::vector<typename NeighborList<D>::Carried> live;
  for (std::size_t c = 0; c < neighbors_.contact_history().size(); ++c)
    if (neighbors_.has_history(c)) live.push_back(neighbors_.carried(c));
  return live;
}

// After loading every particle: this rank keeps those of its slab, and its next step rebuilds
// the list with the histories handed over (every rank has all of them; each takes its pairs').
template <int D>
void Engine<D>::restart_spread(const std::vector<typename NeighborList<D>::Carried>& histories) {
  std::vector<char> elsewhere(particles_.size());
  for (std::size_t i = 0; i < particles_.size(); ++i) elsewhere[i] = !domain_.owns(particles_.position[i]);
  particles_.remove_flagged(elsewhere);
  neighbors_ = NeighborList<D>{};
  configure_neighbor_grid(neighbors_, settings_, container_);
  neighbors_.add_incoming_histories(histories);
}

template <int D>
Particles<D> Engine<D>::gather_particles() const {
  std::vector<typename Particles<D>::Record> mine;
  for (std::size_t i = 0; i < owned(); ++i) mine.push_back(particles_.record(i));
  Bytes bytes;
  append_records(bytes, mine);
  Particles<D> all;
  for (const auto& record : read_records<typename Particles<D>::Record>(domain_.comm().gather(bytes))) all.add(record);
  return all;
}

template <int D>
std::vector<ContactRecord<D>> Engine<D>::gather_contact_records() const {
  Bytes bytes;
  append_records(bytes, records_);
  return read_records<ContactRecord<D>>(domain_.comm().gather(bytes));
}

// ---------------------------------------------------------------- the run over every rank
template <int D>
std::uint64_t Engine<D>::global_count() const {
  return domain_.comm().sum(static_cast<std::uint64_t>(owned()));
}

template <int D>
double Engine<D>::global_mass() const {
  double mass = 0.0;
  for (std::size_t i = 0; i < owned(); ++i) mass += particles_.mass[i];
  return domain_.comm().sum(mass);
}

template <int D>
double Engine<D>::highest_centre(double speed) const {
  const double slow2 = speed * speed;
  double top = 0.0;
  for (std::size_t i = 0; i < owned(); ++i)
    if (norm2(particles_.velocity[i]) < slow2) top = std::max(top, particles_.position[i][D - 1]);
  return domain_.comm().max(top);
}

template <int D>
std::vector<typename Engine<D>::Sphere> Engine<D>::spheres_between(double low, double high) const {
  std::vector<Sphere> mine;
  for (std::size_t i = 0; i < owned(); ++i) {
    const double h = particles_.position[i][D - 1];
    if (h > low && h < high) mine.push_back({particles_.position[i], particles_.diameter[i]});
  }
  return gathered(mine);
}

template <int D>
ContactCounters Engine<D>::global_counters() const {
  const Communicator& comm = domain_.comm();
  const ContactCounters& c = counters_;
  if (!comm.parallel()) return c;
  std::vector<std::uint64_t> sums{c.contacts, c.sliding, c.damping_limited};
  comm.sum_in_place(sums);
  return {sums[0], sums[1], sums[2], comm.max(c.largest_overlap), comm.max(c.largest_normal_force),
          comm.max(c.largest_tangential_force2)};
}

template <int D>
std::uint64_t Engine<D>::global_damping_limited_total() const {
  return domain_.comm().sum(damping_limited_total_);
}

template <int D>
DomainBalance Engine<D>::global_balance() const {
  const Communicator& comm = domain_.comm();
  DomainBalance all = domain_.balance();
  all.migrated = comm.sum(all.migrated);
  all.bytes_sent = comm.sum(all.bytes_sent);
  all.ghosts = comm.sum(static_cast<std::uint64_t>(all.ghosts));
  return all;
}

template void Engine<2>::transfer(io::ArchiveWriter&);
template void Engine<3>::transfer(io::ArchiveWriter&);
template void Engine<2>::transfer(io::ArchiveReader&);
template void Engine<3>::transfer(io::ArchiveReader&);

// ---------------------------------------------------------------- run health
template <int D>
void Engine<D>::check_health() const {
  const Particles<D>& p = particles_;
  const double limit2 = settings_.max_speed * settings_.max_speed;
  const bool check_walls = step_count_ % 16 == 0;
  const std::size_t n = owned();
  // Whether all are well, in a loop without branches (it vectorises: this runs every step);
  // then, only if not, the first failing particle (a reduction, so the diagnosis names the
  // same one for any thread count).
  constexpr double kInfinity = std::numeric_limits<double>::infinity();
  auto well = [&](std::size_t i) {
    const double speed2 = norm2(p.velocity[i]);
    return (speed2 <= limit2) & (speed2 < kInfinity) & (norm2(p.position[i]) < kInfinity);  // false for NaN
  };
  // On one thread no OpenMP team (in_parallel says why).
  bool all_well = true;
  if (threads_ == 1) {
    for (std::size_t i = 0; i < n; ++i) all_well &= well(i);
  } else {
#pragma omp parallel for num_threads(threads_) schedule(static) reduction(&& : all_well)
    for (std::size_t i = 0; i < n; ++i) all_well &= well(i);
  }
  std::size_t fast = n, escaped = n;
  if (!all_well || check_walls) {
#pragma omp parallel for num_threads(threads_) schedule(static) reduction(min : fast, escaped) if (threads_ > 1)
    for (std::size_t i = 0; i < n; ++i) {
      if (!well(i)) fast = std::min(fast, i);
      if (check_walls && !container_.contains(p.position[i], 0.25)) escaped = std::min(escaped, i);
    }
  }
  std::string failure;
  if (fast < n) {
    const double speed2 = norm2(p.velocity[fast]);
    const bool finite = std::isfinite(speed2) && std::isfinite(norm2(p.position[fast]));
    failure = fmt::format(
        "run stopped at t = {:.4f} (step {}): particle {} {} (speed {:.4g}, limit simulation.max_speed = {}). "
        "The integration has blown up; the usual cause is a time step too large for the contact stiffness "
        "reached (time.step = {}, limit {:.3g}); try a smaller time.step or a softer law.",
        time_, step_count_, p.id[fast], finite ? "moves absurdly fast" : "has a non-finite position or velocity",
        std::sqrt(speed2), settings_.max_speed, settings_.step, settings_.step_limit);
  } else if (escaped < n) {
    failure = fmt::format(
        "run stopped at t = {:.4f} (step {}): particle {} escaped the walls at ({:.3f}). The contact forces were too "
        "weak or the time step too large to hold it (time.step = {}, limit {:.3g}).",
        time_, step_count_, p.id[escaped], fmt::join(p.position[escaped].c, ", "), settings_.step,
        settings_.step_limit);
  }
  // A blow-up on one rank stops every rank, each with the messages of all that failed.
  const Communicator& comm = domain_.comm();
  if (comm.parallel() && comm.any(!failure.empty())) {
    if (!failure.empty()) failure = fmt::format("rank {}: {}\n", comm.rank(), failure);
    Bytes mine(reinterpret_cast<const std::byte*>(failure.data()),
               reinterpret_cast<const std::byte*>(failure.data() + failure.size()));
    const Bytes all = comm.all_gather(mine);
    failure.assign(reinterpret_cast<const char*>(all.data()), all.size() - 1);
  }
  if (!failure.empty()) throw SimulationError(failure);
}

// ---------------------------------------------------------------- observers
template <int D>
double Engine<D>::translational_kinetic_energy() const {
  double e = 0;
  for (std::size_t i = 0; i < owned(); ++i) e += 0.5 * particles_.mass[i] * norm2(particles_.velocity[i]);
  return domain_.comm().sum(e);
}

template <int D>
double Engine<D>::rotational_kinetic_energy() const {
  double e = 0;
  for (std::size_t i = 0; i < owned(); ++i)  // a fixed particle (infinite inertia) is at rest
    if (!particles_.fixed[i]) e += 0.5 / particles_.inverse_inertia[i] * spin_norm2(particles_.angular_velocity[i]);
  return domain_.comm().sum(e);
}

template <int D>
double Engine<D>::gravitational_potential_energy() const {
  double e = 0;
  for (std::size_t i = 0; i < owned(); ++i) e -= particles_.mass[i] * dot(gravity_, particles_.position[i]);
  return domain_.comm().sum(e);
}

template <int D>
double Engine<D>::elastic_energy() const {
  return std::visit(
      [&](const auto& law) {
        double e = 0;
        const Particles<D>& p = particles_;
        const std::size_t own = owned();
        for (const auto& pair : neighbors_.pairs()) {
          const double sigma = 0.5 * (p.diameter[pair.i] + p.diameter[pair.j]);
          const double r = norm(p.position[pair.j] - p.position[pair.i]);
          // A pair with a ghost is also its other particle's rank's: half here, half there.
          const double share = pair.i < own && pair.j < own ? 1.0 : 0.5;
          if (r < cutoff_ratio_ * sigma)
            e += share * law.energy(r, {sigma, 0.25 * p.diameter[pair.i] * p.diameter[pair.j] / sigma});
        }
        // A mirror wall moves r = 2h by twice the particle's displacement: half the pair's energy.
        const bool mirror = settings_.conventions.wall == WallModel::mirror;
        for (std::size_t i = 0; i < own; ++i)
          for (const auto& patch : container_.patches) {
            if (!patch.active) continue;
            const double h = norm(patch.nearest(p.position[i]) - p.position[i]);
            const double radius = 0.5 * p.diameter[i];
            const PairShape shape = mirror ? PairShape{p.diameter[i], 0.5 * radius} : PairShape{radius, radius};
            const double r = mirror ? 2.0 * h : h;
            if (r < cutoff_ratio_ * shape.sigma) e += (mirror ? 0.5 : 1.0) * law.energy(r, shape);
          }
        return domain_.comm().sum(e);
      },
      settings_.law);
}

template Particles<2> Engine<2>::gather_particles() const;
template Particles<3> Engine<3>::gather_particles() const;
template std::vector<ContactRecord<2>> Engine<2>::gather_contact_records() const;
template std::vector<ContactRecord<3>> Engine<3>::gather_contact_records() const;
template std::uint64_t Engine<2>::global_count() const;
template std::uint64_t Engine<3>::global_count() const;
template double Engine<2>::global_mass() const;
template double Engine<3>::global_mass() const;
template double Engine<2>::highest_centre(double) const;
template double Engine<3>::highest_centre(double) const;
template std::vector<Engine<2>::Sphere> Engine<2>::spheres_between(double, double) const;
template std::vector<Engine<3>::Sphere> Engine<3>::spheres_between(double, double) const;
template ContactCounters Engine<2>::global_counters() const;
template ContactCounters Engine<3>::global_counters() const;
template std::uint64_t Engine<2>::global_damping_limited_total() const;
template std::uint64_t Engine<3>::global_damping_limited_total() const;
template DomainBalance Engine<2>::global_balance() const;
template DomainBalance Engine<3>::global_balance() const;
template void Engine<2>::check_health() const;
template void Engine<3>::check_health() const;
template double Engine<2>::translational_kinetic_energy() const;
template double Engine<3>::translational_kinetic_energy() const;
template double Engine<2>::rotational_kinetic_energy() const;
template double Engine<3>::rotational_kinetic_energy() const;
template double Engine<2>::gravitational_potential_energy() const;
template double Engine<3>::gravitational_potential_energy() const;
template double Engine<2>::elastic_energy() const;
template double Engine<3>::elastic_energy() const;

}  // namespace hopperdem
