#include "hopperdem/sim/engine.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>

#include "hopperdem/contact/pair_kernel.hpp"
#include "hopperdem/errors.hpp"

namespace hopperdem {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// Height of the top layer of the en-masse lattice (fill.method = "lattice"), roughly.
double lattice_top_height(const Settings& s) {
  const double width = s.container == ContainerKind::hopper ? s.hopper.diameter : s.box.width;
  const double per_layer = std::pow(std::max(1.0, std::floor(width / s.fill.lattice_spacing)), s.dimension - 1);
  return s.fill.lattice_bottom + s.fill.lattice_spacing * (s.count / per_layer + 2);
}

// One rank's part of a spread checkpoint: records of one kind, as their bytes.
template <class T>
std::vector<T> records_of(io::ArchiveReader& archive) {
  Bytes part;
  archive(part);
  if (part.size() % sizeof(T) != 0) archive.fail("a rank's part of the particles or histories cut short");
  return read_records<T>(part);
}

}  // namespace

template <int D>
Container<D> build_container(const Settings& s) {
  if (s.container == ContainerKind::mesh) {
    if constexpr (D == 3) return build_mesh_container(s.mesh_surfaces, s.feature_angle);
    else throw InputError("container.kind = \"mesh\" is for spheres only (simulation.dimension = 3)");
  }
  return s.container == ContainerKind::hopper ? build_hopper<D>(s.hopper) : build_box<D>(s.box);
}
template Container<2> build_container(const Settings&);
template Container<3> build_container(const Settings&);

template <int D>
void configure_neighbor_grid(NeighborList<D>& list, const Settings& settings, const Container<D>& container) {
  // The grid covers the container, the fall to the removal depth and room above the top
  // (lattice release, bouncing); its cells fit the largest particle (σ = 1) ever inserted.
  Vec<D> lower = container.lower, upper = container.upper;
  for (int k = 0; k < D - 1; ++k) {
    lower[k] -= 1.0;
    upper[k] += 1.0;
  }
  lower[D - 1] = -settings.removal_depth - 2.0;
  const double lattice_top = settings.fill.method == FillMethod::lattice ? lattice_top_height(settings) : 0.0;
  upper[D - 1] = std::max(container.top(), lattice_top) + 10.0;
  list.configure(lower, upper, cutoff_ratio(settings.law), settings.skin);
}
template void configure_neighbor_grid(NeighborList<2>&, const Settings&, const Container<2>&);
template void configure_neighbor_grid(NeighborList<3>&, const Settings&, const Container<3>&);

template <int D>
Engine<D>::Engine(const Settings& settings, const Communicator& comm)
    : settings_(settings), container_(build_container<D>(settings)),
      // The ghost layer: the largest cut-off (σ = 1) plus the skin; slabs cut over the container.
      domain_(comm, 0.0, container_.top(), hopperdem::cutoff_ratio(settings.law) + settings.skin,
              settings.rebalance_threshold) {
  for (int k = 0; k < D; ++k) gravity_[k] = settings.gravity.size() == D ? settings.gravity[k] : 0.0;
  if (settings.gravity.size() != D) gravity_[D - 1] = -1.0;
  cutoff_ratio_ = hopperdem::cutoff_ratio(settings.law);
  if (container_.patches.size() > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max()))
    throw InputError("too many wall patches");  // int32 in WallHistory
  threads_ = resolve_threads(settings.threads);
  thread_counters_.resize(threads_);
  thread_records_.resize(threads_);
  deferred_.resize(threads_);
  wall_materials_ = {settings.wall_pair};
  patch_material_.assign(container_.patches.size(), 0);
  for (std::size_t w = 0; w < container_.patches.size() && !settings.surface_pairs.empty(); ++w) {
    const MaterialPair& own = settings.surface_pairs.at(container_.patches[w].surface);
    auto known = std::find(wall_materials_.begin(), wall_materials_.end(), own);
    if (known == wall_materials_.end()) known = wall_materials_.insert(known, own);
    patch_material_[w] = static_cast<std::uint8_t>(known - wall_materials_.begin());
  }
  if (wall_materials_.size() > 255) throw InputError("more than 255 distinct wall materials");
  wall_batches_.resize(threads_ * wall_materials_.size());
  configure_neighbor_grid(neighbors_, settings, container_);
}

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
    ContactCounters counters = counters_;
    std::vector<std::uint64_t> sums{counters.contacts, counters.sliding, counters.damping_limited,
                                    damping_limited_total_};
    if (spread) {
      comm.sum_in_place(sums);
      counters = {sums[0], sums[1], sums[2], comm.max(counters.largest_overlap),
                  comm.max(counters.largest_normal_force), comm.max(counters.largest_tangential_force2)};
    }
    archive(counters);
    archive(sums[3]);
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
      hold_gate_start();
      place_gate();
    }
  }
  if (!spread) {
    particles_.transfer(archive);
    neighbors_.transfer(archive, particles_);
    if constexpr (Archive::loading)
      if (domain_.active()) restart_spread(live_histories());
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
    if (norm2(neighbors_.contact_history()[c]) > 0.0) live.push_back({neighbors_.contact_key(c), neighbors_.contact_history()[c]});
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
template void Engine<2>::transfer(io::ArchiveWriter&);
template void Engine<3>::transfer(io::ArchiveWriter&);
template void Engine<2>::transfer(io::ArchiveReader&);
template void Engine<3>::transfer(io::ArchiveReader&);

template <int D>
void Engine<D>::add_particle(ParticleId id, const Vec<D>& position, const Vec<D>& velocity,
                             const Spin<D>& angular_velocity, double diameter, int species,
                             std::optional<double> inserted) {
  domain_.drop_ghosts(particles_);  // found anew at the rebuild this asks for
  particles_.add(id, position, velocity, angular_velocity, diameter, inserted.value_or(time_), species);
  // Inserted away from every contact, so gravity is the whole force of its first half-kick.
  particles_.force.back() = particles_.mass.back() * gravity_;
  neighbors_.invalidate();
}

template <int D>
void Engine<D>::remove_flagged(const std::vector<char>& remove) {
  domain_.on_removal(remove);
  neighbors_.remove_particles(remove);
  particles_.remove_flagged(remove);
}

template <int D>
void Engine<D>::start() {
  rebuild_neighbors(false);
  compute_forces();
}

// ---------------------------------------------------------------- the time step
template <int D>
void Engine<D>::step() {
  const double dt = settings_.step;
  auto t0 = Clock::now();
  half_kick();
  drift();
  if (gate_travel_left_ > 0.0) move_gate(dt);
  stage_times_.integration += seconds_since(t0);

  t0 = Clock::now();
  update_neighbors();
  stage_times_.neighbors += seconds_since(t0);

  compute_forces();

  t0 = Clock::now();
  half_kick();
  stage_times_.integration += seconds_since(t0);

  time_ = static_cast<double>(++step_count_) * dt;

  t0 = Clock::now();
  check_health();
  stage_times_.bookkeeping += seconds_since(t0);
}

template <int D>
void Engine<D>::slide_gate(const Vec<D>& velocity) {
  Bounds<D> gate{};
  bool first = true;
  for (const auto& patch : container_.patches)
    if (patch.is_gate) {
      if (first) gate = patch.bounds(), first = false;
      gate.include(patch.bounds());
    }
  const double speed = norm(velocity);
  if (first || speed <= 0.0) return;
  double width = 0.0;  // the gate's extent along the way it slides
  for (int k = 0; k < D; ++k) width += std::abs(velocity[k] / speed) * (gate.upper[k] - gate.lower[k]);
  gate_velocity_ = velocity;
  gate_travel_left_ = width;
  hold_gate_start();
}

template <int D>
void Engine<D>::hold_gate_start() {
  gate_start_.clear();
  for (auto& patch : container_.patches) {
    gate_start_.push_back(patch.shape);
    if (patch.is_gate) patch.velocity = gate_velocity_;
  }
}

template <int D>
void Engine<D>::place_gate() {
  if constexpr (D == 3)
    for (std::size_t w = 0; w < container_.patches.size(); ++w)
      if (container_.patches[w].is_gate) {
        Triangle moved = std::get<Triangle>(gate_start_[w]);  // a mesh's (io/scenario checks)
        moved.translate(gate_moved_);
        container_.patches[w].shape = moved;
      }
  patch_grid_stale_ = true;
}

template <int D>
void Engine<D>::move_gate(double dt) {
  const Vec<D> step = dt * gate_velocity_;
  gate_moved_ += step;
  place_gate();
  gate_travel_left_ -= norm(step);
  wall_travel_since_rebuild_ += norm(step);
  if (gate_travel_left_ <= 0.0) {  // out of the way: gone
    gate_travel_left_ = 0.0;
    gate_velocity_ = {};
    for (auto& patch : container_.patches)
      if (patch.is_gate) patch.active = false, patch.velocity = {};
  }
}

template <int D>
void Engine<D>::update_neighbors() {
  // Every rank rebuilds when any must: the ghosts and migration go with the rebuild. A moving
  // wall counts as a particle does: the wall candidates hold for half a skin of its travel.
  const bool rebuild = domain_.comm().any(neighbors_.needs_rebuild(particles_, threads_, owned())) ||
                       wall_travel_since_rebuild_ > 0.5 * neighbors_.skin();
  if (rebuild) {
    wall_travel_since_rebuild_ = 0.0;
    rebuild_neighbors(settings_.sort_interval > 0 && neighbors_.rebuilds() % settings_.sort_interval == 0);
  } else {
    if (domain_.active()) domain_.update_ghosts(particles_);
    neighbors_.update_contacts(particles_, threads_);
  }
}

// Over MPI ranks: particles to their owners first, then (optionally) the re-ordering, then the
// ghosts. The re-ordering along the cell grid puts neighbours close in memory; histories are
// keyed by id and survive it.
template <int D>
void Engine<D>::rebuild_neighbors(bool sort) {
  if (domain_.active()) domain_.redistribute(particles_, neighbors_);
  if (sort) sort_particles();
  if (domain_.active()) domain_.build_ghosts(particles_);
  neighbors_.rebuild(particles_, cutoff_ratio_, threads_, owned());
}

// Velocity Verlet half-kick for translation and rotation (SPEC §3.4, eqs 7–8).
template <int D>
void Engine<D>::half_kick() {
  const double half_dt = 0.5 * settings_.step;
  Particles<D>& p = particles_;
  const std::size_t n = owned();  // ghosts move with their owners
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    p.velocity[i] += (half_dt * p.inverse_mass[i]) * p.force[i];
    p.angular_velocity[i] += (half_dt * p.inverse_inertia[i]) * p.torque[i];
  }
}

template <int D>
void Engine<D>::sort_particles() {
  const std::size_t n = particles_.size();
  std::vector<std::pair<std::int64_t, std::uint32_t>> keys(n);
  for (std::size_t i = 0; i < n; ++i) keys[i] = {neighbors_.cell_key(particles_.position[i]), static_cast<std::uint32_t>(i)};
  std::sort(keys.begin(), keys.end());
  std::vector<std::uint32_t> order(n);
  for (std::size_t k = 0; k < n; ++k) order[k] = keys[k].second;
  particles_.permute(order);
}

template <int D>
void Engine<D>::drift() {
  const double dt = settings_.step;
  Particles<D>& p = particles_;
  const std::size_t n = owned();
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (std::size_t i = 0; i < n; ++i) p.position[i] += dt * p.velocity[i];
}

template <int D>
void Engine<D>::compute_forces() {
  Particles<D>& p = particles_;
  const std::size_t n = p.size();
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    p.force[i] = p.mass[i] * gravity_;
    p.torque[i] = Spin<D>{};
  }
  for (auto& c : thread_counters_) c = {};
  records_.clear();
  // Each pass's records joined in thread order, the pairs' before the walls': the order of
  // one thread (each thread's share is contiguous).
  auto join_records = [&] {
    for (auto& r : thread_records_) {
      records_.insert(records_.end(), r.begin(), r.end());
      r.clear();
    }
  };
  // Dispatch on the normal law and the tangential model once per force pass, not per contact.
  std::visit(
      [&](const auto& law, const auto& tangential) {
        auto t0 = Clock::now();
        pair_forces(law, tangential);
        join_records();
        stage_times_.pair_forces += seconds_since(t0);
        t0 = Clock::now();
        wall_forces(law, tangential);
        join_records();
        stage_times_.wall_forces += seconds_since(t0);
      },
      settings_.law, settings_.tangential);
  counters_ = {};
  for (const auto& c : thread_counters_) counters_.merge(c);
  damping_limited_total_ += counters_.damping_limited;
}

// One particle–particle contact of the pair list (SPEC §3), added through `sink`.
template <int D>
template <class Law, class Tangential>
void Engine<D>::pair_contact(const Law& law, const Tangential& tangential, std::size_t k, ForceSink<D>& sink,
                             ContactCounters& counters, std::vector<ContactRecord<D>>& records) {
  Particles<D>& p = particles_;
  const MaterialPair& material = settings_.particle_pair;
  const ContactConventions& conventions = settings_.conventions;
  const std::uint32_t i = neighbors_.contact_pairs()[k].i, j = neighbors_.contact_pairs()[k].j;
  Vec<D>& history = neighbors_.contact_history()[k];
  const Vec<D> separation_vector = p.position[j] - p.position[i];
  const double r2 = norm2(separation_vector);
  const double diameter_sum = p.diameter[i] + p.diameter[j];
  const double sigma = 0.5 * diameter_sum;  // σ_ij (SPEC §2)
  const double cutoff = cutoff_ratio_ * sigma;
  if (r2 >= cutoff * cutoff) {
    history = {};  // the contact has ended: its history is deleted (SPEC §3.3)
    return;
  }
  const double r = std::sqrt(r2);
  const double inverse_r = 1.0 / r;
  const Vec<D> normal = separation_vector * inverse_r;
  const double radius_i = 0.5 * p.diameter[i], radius_j = 0.5 * p.diameter[j];
  const double inverse_sum = 1.0 / diameter_sum;  // shared by the lever arm and R*
  // Lever arms divide the centre line in the ratio of the diameters (SPEC §3.3.1).
  const bool by_ratio = conventions.lever_arm == LeverArm::diameter_ratio;
  const double lever_i = by_ratio ? r * p.diameter[i] * inverse_sum : radius_i;
  const double lever_j = by_ratio ? r - lever_i : radius_j;
  const Vec<D> velocity_i = p.velocity[i] + cross(p.angular_velocity[i], lever_i * normal);
  const Vec<D> velocity_j = p.velocity[j] - cross(p.angular_velocity[j], lever_j * normal);
  const ContactGeometry<D> geometry{normal,
                                    r,
                                    inverse_r,
                                    {sigma, 0.5 * p.diameter[i] * p.diameter[j] * inverse_sum},  // R*
                                    cutoff,
                                    1.0 / (p.inverse_mass[i] + p.inverse_mass[j]),
                                    velocity_i - velocity_j};
  // A pair with a ghost (the other rank's particle) is counted and listed where its lower id
  // (i) is owned; its force is found on both ranks.
  const bool counted = i < owned();
  ContactCounters not_counted;
  const ContactResult<D> f = contact_force(law, tangential, geometry, history, material, settings_.step,
                                           counted ? counters : not_counted, conventions);
  sink.add(i, f.force_on_i, cross(lever_i * normal, f.tangential));   // T_i = a_i n × F_t (SPEC §3.4)
  sink.add(j, -f.force_on_i, cross(lever_j * normal, f.tangential));  // T_j = a_j n × F_t
  if (recording_ == Recording::all && counted)
    records.push_back({false, p.id[i], p.id[j], p.position[i] + lever_i * normal, normal, f.force_on_i,
                       f.elastic_normal, f.tangential, history,
                       tangential.displacement_limit(material, cutoff - r, f.total_normal, f.normal_stiffness)});
}

// The pair loop, over the contact list. With several threads each works on a contiguous share
// of it, adding straight into the particles it is the first share to touch and deferring the
// rest, added after it in share order (ForceSink): each particle's forces are summed in list
// order whatever the thread count, so the bits are those of one thread. A share goes through
// the vector pass (contact/pair_kernel.hpp, the same bits as the scalar loop) unless the
// contacts are to be listed for a measurement or simulation.vector_pass is off.
template <int D>
template <class Law, class Tangential>
void Engine<D>::pair_forces(const Law& law, const Tangential& tangential) {
  Particles<D>& p = particles_;
  const std::size_t pairs = neighbors_.contact_pairs().size(), n = p.size();
  const bool vector = settings_.vector_pass && recording_ != Recording::all;
  auto share = [&](std::size_t begin, std::size_t end, ForceSink<D> sink, ContactCounters& counters,
                   std::vector<ContactRecord<D>>& records) {
    if (!vector) {
      for (std::size_t k = begin; k < end; ++k) pair_contact(law, tangential, k, sink, counters, records);
      return;
    }
    vector_pair_pass(PairPass<D>{particle_rows_.data(), neighbors_.contact_pairs().data(),
                                 neighbors_.contact_history().data(), begin, end, owned(), law, tangential,
                                 settings_.particle_pair, settings_.conventions, cutoff_ratio_, settings_.step, sink,
                                 &counters});
  };
  if (vector) {
    particle_rows_.resize(n);
#pragma omp parallel num_threads(threads_)
    pack_rows(p, n * thread_index() / threads_, n * (thread_index() + 1) / threads_, particle_rows_.data());
  }
  if (threads_ == 1) {
    share(0, pairs, {p.force.data(), p.torque.data()}, thread_counters_[0], thread_records_[0]);
    return;
  }
  // Which share touches each slot first, found again whenever the contact list changes.
  const auto& contact_pairs = neighbors_.contact_pairs();
  if (first_share_revision_ != neighbors_.contact_revision() || first_share_.size() != n) {
    first_share_.assign(n, std::numeric_limits<std::uint16_t>::max());
#pragma omp parallel num_threads(threads_)
    {
      const auto t = static_cast<std::uint16_t>(thread_index());
      auto claim = [&](std::uint32_t slot) {  // the lowest share wins
        std::atomic_ref<std::uint16_t> first(first_share_[slot]);
        std::uint16_t seen = first.load(std::memory_order_relaxed);
        while (t < seen && !first.compare_exchange_weak(seen, t, std::memory_order_relaxed)) {
        }
      };
      for (std::size_t k = pairs * t / threads_; k < pairs * (t + 1) / threads_; ++k) {
        claim(contact_pairs[k].i);
        claim(contact_pairs[k].j);
      }
    }
    first_share_revision_ = neighbors_.contact_revision();
  }
#pragma omp parallel num_threads(threads_)
  {
    const int t = thread_index();
    ContactCounters counters;  // on this thread's stack: the threads' counters would share cache lines
    deferred_[t].clear();
    share(pairs * t / threads_, pairs * (t + 1) / threads_,
          {p.force.data(), p.torque.data(), first_share_.data(), static_cast<std::uint16_t>(t), &deferred_[t]}, counters,
          thread_records_[t]);
    thread_counters_[t].merge(counters);
#pragma omp barrier
    // The deferred terms in share order, each thread adding those on its own range of slots.
    const std::size_t low = n * t / threads_, high = n * (t + 1) / threads_;
    for (int u = 1; u < threads_; ++u)
      for (const auto& term : deferred_[u])
        if (term.slot >= low && term.slot < high) {
          p.force[term.slot] += term.force;
          p.torque[term.slot] += term.torque;
        }
  }
}

// Particle–wall contacts: the mirror-image particle of SPEC §4, one history per
// (particle, patch), one contact where two patches of a surface meet at the same point,
// and the history handed on when the nearest point moves to the neighbouring patch. Each
// particle's contacts and histories are its own, so particles are independent.
template <int D>
template <class Law, class Tangential>
void Engine<D>::wall_forces(const Law& law, const Tangential& tangential) {
  struct Candidate {
    int patch;
    Vec<D> point;
    double distance2;
  };
  Particles<D>& p = particles_;
  const auto& patches = container_.patches;
  const std::size_t materials = wall_materials_.size();
  const ContactConventions& conventions = settings_.conventions;
  const bool mirror = conventions.wall == WallModel::mirror;
  const double dt = settings_.step;
  bool overfull = false;
  // The contacts are found particle by particle, computed a batch at a time (by the vector
  // kernel, or by contact_force one by one where it lacks the law or is switched off), then
  // added to their particles in order.
  const bool vector = settings_.vector_pass;
  if (wall_candidates_revision_ != neighbors_.revision()) find_wall_candidates();
  const bool listed = patches.size() > 64;  // candidates in lists, else in a bit mask
  const bool meshed = container_.kind == ContainerKind::mesh;

#pragma omp parallel num_threads(threads_) reduction(|| : overfull)
  {
    const int t = thread_index();
    ContactCounters counters;  // on this thread's stack (no false sharing), merged below
    auto& records = thread_records_[t];
    std::array<Candidate, WallHistory<D>::kCapacity + 1> candidates;
    std::vector<Candidate> in_reach;  // a particle's patches within its reach, before merging
    // The batch's contacts: whose, which of its wall histories, where, and the lever arm.
    struct Owner {
      std::uint32_t particle;
      int slot, patch;
      Vec<D> point;
      double lever;
    };
    ContactBatch<D>* batches = &wall_batches_[t * materials];
    std::vector<std::array<Owner, ContactBatch<D>::kCapacity>> owners_of(materials);
    for (std::size_t m = 0; m < materials; ++m) batches[m].count = 0;
    auto flush = [&](std::size_t m) {
      ContactBatch<D>& batch = batches[m];
      const auto& owners = owners_of[m];
      const MaterialPair& material = wall_materials_[m];
      if (vector) {
        vector_contact_batch(batch, settings_.law, settings_.tangential, material, conventions, dt, counters);
      } else {
        for (std::size_t m = 0; m < batch.count; ++m) {
          Vec<D> displacement = batch.get(batch.displacement, m);
          batch.set_result(m, contact_force(law, tangential, batch.geometry(m), displacement, material, dt, counters,
                                            conventions),
                           displacement);
        }
      }
      for (std::size_t m = 0; m < batch.count; ++m) {
        const Owner& owner = owners[m];
        const std::size_t i = owner.particle;
        const Vec<D> normal = batch.get(batch.normal, m), force = batch.get(batch.force_on_i, m),
                     tangential_force = batch.get(batch.tangential, m), displacement = batch.get(batch.displacement, m);
        p.force[i] += force;
        p.torque[i] += cross(owner.lever * normal, tangential_force);
        p.wall_history[i].displacement[owner.slot] = displacement;
        if (recording_ != Recording::none)
          records.push_back({true, p.id[i], static_cast<std::uint64_t>(owner.patch), owner.point, normal, force,
                             batch.elastic_normal[m], tangential_force, displacement,
                             tangential.displacement_limit(material, batch.cutoff[m] - batch.separation[m],
                                                           batch.total_normal[m], batch.normal_stiffness[m])});
      }
      batch.count = 0;
    };
    // Only this rank's particles near a wall (a ghost's wall contacts are its owner's; the
    // others have no wall history: find_wall_candidates ended it).
#pragma omp for schedule(static)
    for (std::size_t q = 0; q < near_wall_.size(); ++q) {
      const std::size_t i = near_wall_[q];
      const double reach = 0.5 * cutoff_ratio_ * p.diameter[i];  // 2h < σ_c
      int found = 0;
      // One contact per point of a surface: two patches of a surface with the same nearest
      // point (their shared edge or corner) are one contact, and so are two triangles of one
      // smooth region whose planes differ by less than the feature angle (a sphere over a
      // flat triangulation, in a shallow fold, or over a seam of a faceted cylinder): the
      // nearer one stands. Triangles of a region facing other ways (across a narrow tube) are
      // other contacts.
      const Vec<D>& x = p.position[i];
      auto within_reach = [&](std::size_t w, auto&& use) {
        if (!patches[w].active) return;
        const Vec<D> point = patches[w].nearest(x);
        if (const double distance2 = norm2(point - x); distance2 < reach * reach)
          use(Candidate{static_cast<int>(w), point, distance2});
      };
      // The patches it may touch, in order (most particles: none).
      auto each_patch = [&](auto&& use) {
        if (listed)
          for (std::uint32_t k = candidate_start_[q]; k < candidate_start_[q + 1]; ++k) use(candidate_patches_[k]);
        else
          for (std::uint64_t near = wall_candidates_[i]; near; near &= near - 1)
            use(static_cast<std::size_t>(std::countr_zero(near)));
      };
      // A triangle whose nearest point is on its edge or corner, and on a nearer triangle of
      // its surface, is no contact: the surface comes closer beside it (all the facets near a
      // cone's apex, the face beyond a convex edge).
      auto shadowed = [&](const Candidate& c) {
        const WallPatch<D>& patch = patches[c.patch];
        if (patch.smooth_region < 0) return false;  // an analytic patch
        if constexpr (D == 3)
          if (norm2(cross(x - c.point, patch.plane_normal)) < 1e-18 * c.distance2) return false;  // inside the face
        return std::any_of(in_reach.begin(), in_reach.end(), [&](const Candidate& nearer) {
          const WallPatch<D>& other = patches[nearer.patch];
          return nearer.distance2 < c.distance2 && other.surface == patch.surface &&
                 std::abs(dot(c.point - nearer.point, other.plane_normal)) < 1e-9 &&  // in its plane, first
                 norm2(other.nearest(c.point) - c.point) < 1e-18;
        });
      };
      auto consider = [&](const Candidate& candidate) {
        const auto w = static_cast<std::size_t>(candidate.patch);
        const Vec<D>& point = candidate.point;
        const double distance2 = candidate.distance2;
        const int region = patches[w].smooth_region;
        for (int c = 0; c < found; ++c) {
          const WallPatch<D>& earlier = patches[candidates[c].patch];
          if (earlier.surface != patches[w].surface) continue;
          const bool same = norm2(candidates[c].point - point) < 1e-20 ||
                            (region >= 0 && earlier.smooth_region == region &&
                             std::abs(dot(earlier.plane_normal, patches[w].plane_normal)) > container_.feature_cosine);
          if (!same) continue;
          if (distance2 < candidates[c].distance2) candidates[c] = {static_cast<int>(w), point, distance2};
          return;
        }
        candidates[found++] = {static_cast<int>(w), point, distance2};
      };
      if (meshed) {  // all within reach first: a triangle may be shadowed by one listed after it
        in_reach.clear();
        each_patch([&](std::size_t w) { within_reach(w, [&](const Candidate& c) { in_reach.push_back(c); }); });
        for (const Candidate& c : in_reach)
          if (found <= WallHistory<D>::kCapacity && !shadowed(c)) consider(c);
      } else {
        each_patch([&](std::size_t w) {
          if (found <= WallHistory<D>::kCapacity) within_reach(w, consider);
        });
      }
      if (found > WallHistory<D>::kCapacity) {
        overfull = true;
        found = WallHistory<D>::kCapacity;
      }
      WallHistory<D>& old = p.wall_history[i];
      if (found == 0) {  // most particles: nothing to compute, and no history to rewrite unless one ended
        if (!old.empty()) old = {};
        continue;
      }
      WallHistory<D> fresh;
      auto touching = [&](int patch) {
        return std::any_of(candidates.begin(), candidates.begin() + found,
                           [&](const Candidate& c) { return c.patch == patch; });
      };
      for (int c = 0; c < found; ++c) {
        const Candidate& contact = candidates[c];
        // Its own history, else that of a patch of the same surface it has just left.
        int slot = -1;
        for (int s = 0; s < WallHistory<D>::kCapacity && slot < 0; ++s)
          if (old.patch[s] == contact.patch) slot = s;
        for (int s = 0; s < WallHistory<D>::kCapacity && slot < 0; ++s)
          if (old.patch[s] >= 0 && patches[old.patch[s]].surface == patches[contact.patch].surface &&
              !touching(old.patch[s]))
            slot = s;
        Vec<D> displacement = slot >= 0 ? old.displacement[slot] : Vec<D>{};
        if (slot >= 0) old.patch[slot] = -1;  // handed on once

        const double h = std::sqrt(contact.distance2);
        const double inverse_h = 1.0 / h;
        const Vec<D> normal = (contact.point - p.position[i]) * inverse_h;
        const double radius = 0.5 * p.diameter[i];
        // Mirror image (SPEC §4): r = 2h, σ_ij = d_i, R* = R_i/2. Plane: r = h, σ_ij = R* = R_i.
        const double separation = mirror ? 2.0 * h : h;
        const PairShape shape = mirror ? PairShape{p.diameter[i], 0.5 * radius} : PairShape{radius, radius};
        const double lever = conventions.lever_arm == LeverArm::diameter_ratio ? h : radius;
        const ContactGeometry<D> geometry{normal,
                                          separation,
                                          mirror ? 0.5 * inverse_h : inverse_h,  // 1/(2h) exactly
                                          shape,
                                          cutoff_ratio_ * shape.sigma,
                                          p.mass[i],  // m_eff = m_i (SPEC §4)
                                          p.velocity[i] + cross(p.angular_velocity[i], lever * normal) -
                                              patches[contact.patch].velocity};
        fresh.patch[c] = static_cast<std::int32_t>(contact.patch);  // its δ_t comes with the batch
        const std::size_t m = patch_material_[contact.patch];
        owners_of[m][batches[m].count] = {static_cast<std::uint32_t>(i), c, contact.patch, contact.point, lever};
        batches[m].add(geometry, displacement);
      }
      old = fresh;  // contacts not seen this step have ended: their histories go
      for (std::size_t m = 0; m < materials; ++m)
        if (batches[m].count + WallHistory<D>::kCapacity > ContactBatch<D>::kCapacity) flush(m);  // room for the next
    }
    for (std::size_t m = 0; m < materials; ++m) flush(m);
    thread_counters_[t].merge(counters);
  }
  if (domain_.comm().any(overfull))  // every rank stops, not only the one that found it
    throw SimulationError(fmt::format("t = {:.4f}: a particle touches more than {} wall patches at once", time_,
                                      WallHistory<D>::kCapacity));
}

// The wall patches each particle may touch before the next neighbour rebuild: those within its
// reach plus the skin. Between rebuilds a particle moves less than half the skin from where
// the list was built, and this is found at that build or later, so less than the skin from
// here. Removal (renumbering) and a rebuild make it anew. Up to 64 patches (one bit each).
// A particle with none cannot touch a wall before then: its wall histories end here.
template <int D>
void Engine<D>::find_wall_candidates() {
  Particles<D>& p = particles_;
  const auto& patches = container_.patches;
  const std::size_t n = owned();
  wall_candidates_revision_ = neighbors_.revision();
  const double skin = neighbors_.skin();
  if (patches.size() > 64) {
    find_listed_wall_candidates();
    return;
  }
  wall_candidates_.resize(n);
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    const double reach = 0.5 * cutoff_ratio_ * p.diameter[i] + skin;
    std::uint64_t near = 0;
    for (std::size_t w = 0; w < patches.size(); ++w)
      if (patches[w].may_touch(p.position[i], reach) && norm2(patches[w].nearest(p.position[i]) - p.position[i]) < reach * reach)
        near |= std::uint64_t{1} << w;
    wall_candidates_[i] = near;
    if (!near && !p.wall_history[i].empty()) p.wall_history[i] = {};
  }
  near_wall_.clear();
  for (std::size_t i = 0; i < n; ++i)
    if (wall_candidates_[i]) near_wall_.push_back(static_cast<std::uint32_t>(i));
}

// Beyond 64 patches (a mesh's triangles): each particle's candidates listed, from the patches
// of its cell in a grid over the walls (made again when a larger particle needs a wider reach).
template <int D>
void Engine<D>::find_listed_wall_candidates() {
  Particles<D>& p = particles_;
  const auto& patches = container_.patches;
  const std::size_t n = owned();
  const double skin = neighbors_.skin();
  double widest = 0.0;
  for (std::size_t i = 0; i < n; ++i) widest = std::max(widest, 0.5 * cutoff_ratio_ * p.diameter[i] + skin);
  if (patch_grid_.empty() || patch_grid_stale_ || widest > patch_grid_.reach())
    patch_grid_ = PatchGrid<D>(patches, std::max(widest, 0.5 * cutoff_ratio_ + skin));
  patch_grid_stale_ = false;
  near_wall_.clear();
  candidate_start_.assign(1, 0);
  candidate_patches_.clear();
  for (std::size_t i = 0; i < n; ++i) {
    const double reach = 0.5 * cutoff_ratio_ * p.diameter[i] + skin;
    const std::size_t before = candidate_patches_.size();
    for (const std::uint32_t w : patch_grid_.near(p.position[i]))
      if (patches[w].may_touch(p.position[i], reach) && norm2(patches[w].nearest(p.position[i]) - p.position[i]) < reach * reach)
        candidate_patches_.push_back(w);
    if (candidate_patches_.size() == before) {
      if (!p.wall_history[i].empty()) p.wall_history[i] = {};
      continue;
    }
    near_wall_.push_back(static_cast<std::uint32_t>(i));
    candidate_start_.push_back(static_cast<std::uint32_t>(candidate_patches_.size()));
  }
}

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
  bool all_well = true;
#pragma omp parallel for num_threads(threads_) schedule(static) reduction(&& : all_well)
  for (std::size_t i = 0; i < n; ++i) all_well &= well(i);
  std::size_t fast = n, escaped = n;
  if (!all_well || check_walls) {
#pragma omp parallel for num_threads(threads_) schedule(static) reduction(min : fast, escaped)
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
        std::sqrt(speed2), settings_.max_speed, settings_.step, time_step_limit(settings_));
  } else if (escaped < n) {
    failure = fmt::format(
        "run stopped at t = {:.4f} (step {}): particle {} escaped the walls at ({:.3f}). The contact forces were too "
        "weak or the time step too large to hold it (time.step = {}, limit {:.3g}).",
        time_, step_count_, p.id[escaped], fmt::join(p.position[escaped].c, ", "), settings_.step,
        time_step_limit(settings_));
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
  for (std::size_t i = 0; i < owned(); ++i)
    e += 0.5 / particles_.inverse_inertia[i] * spin_norm2(particles_.angular_velocity[i]);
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

// ---------------------------------------------------------------- time-step check
double time_step_limit(const Settings& s, std::string* detail) {
  const int d = s.dimension;
  const double smallest = s.sizes.smallest();
  const double mass = d == 2 ? smallest * smallest : smallest * smallest * smallest;
  const double effective_mass = 0.5 * mass;  // two of the smallest particles
  const double random_speed = std::sqrt(static_cast<double>(d)) * s.fill.random_speed;
  // The highest fall before the first impact: the insertion slab, the lattice's top layer,
  // or (particles from a file) the container's height.
  double drop = 0.0;
  switch (s.fill.method) {
    case FillMethod::gradual:
      drop = s.fill.slab == SlabPlacement::surface ? s.fill.gap + s.fill.thickness + 1.0
                                                   : (s.container == ContainerKind::hopper ? s.hopper.height
                                                                                          : s.box.height);
      break;
    case FillMethod::lattice: drop = lattice_top_height(s); break;
    case FillMethod::file:
    case FillMethod::none:
      drop = s.container == ContainerKind::hopper ? s.hopper.height : s.box.height;
      if (s.container == ContainerKind::mesh) {  // from the lowest corner to the highest
        double low = INFINITY, high = -INFINITY;
        for (const MeshSurface& surface : s.mesh_surfaces)
          for (const Vec3& x : surface.mesh.vertices) low = std::min(low, x[2]), high = std::max(high, x[2]);
        drop = high > low ? high - low : 0.0;
      }
      break;
  }
  const double impact_speed = std::sqrt(s.fill.initial_speed * s.fill.initial_speed + 2.0 * drop) + random_speed;
  const PairShape shape{smallest, 0.25 * smallest};
  return std::visit(
      [&](const auto& law) {
        const double cutoff = law.cutoff_ratio() * shape.sigma;
        const double r_impact = separation_where([&](double r) { return law.energy(r, shape); }, cutoff,
                                                 0.5 * effective_mass * impact_speed * impact_speed);
        const double r_load = separation_where([&](double r) { return law.force(r, shape); }, cutoff, s.design_load);
        const double k_max = std::max(law.stiffness(r_impact, shape), law.stiffness(r_load, shape));
        const double limit = s.stability_factor * std::sqrt(effective_mass / k_max);
        if (detail)
          *detail = fmt::format(
              "stiffest contact: k_N = {:.4g} (impact at {:.3g} \u221a(g\u03c3) reaches k_N = {:.4g}; the design load "
              "time.design_load = {} mg reaches k_N = {:.4g}), m_eff = {:.4g}; limit = time.stability_factor ({}) "
              "\u00d7 \u221a(m_eff/k_N) = {:.4g}",
              k_max, impact_speed, law.stiffness(r_impact, shape), s.design_load, law.stiffness(r_load, shape),
              effective_mass, s.stability_factor, limit);
        return limit;
      },
      s.law);
}

template class Engine<2>;
template class Engine<3>;

}  // namespace hopperdem
