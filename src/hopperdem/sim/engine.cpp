// The engine's step: its set-up, insertion and removal, velocity Verlet, the neighbour list
// with migration, the force passes and the pair loop. The walls and the gate are in
// engine_walls.cpp; the checkpoint, the health checks and the observers in engine_state.cpp.
#include "hopperdem/sim/engine.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "hopperdem/contact/pair_kernel.hpp"
#include "hopperdem/errors.hpp"

namespace hopperdem {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

}  // namespace

template <int D>
Container<D> build_container(const EngineSettings& s) {
  Container<D> c;
  if (s.container == ContainerKind::mesh) {
    if constexpr (D == 3) {
      c = build_mesh_container(s.mesh_surfaces, s.feature_angle);
      c.geometry = mesh_geometry(s.hopper, s.mesh_shape, c.lower, c.upper);
    }
    else throw InputError("container.kind = \"mesh\" is for spheres only (simulation.dimension = 3)");
  } else {
    c = s.container == ContainerKind::hopper ? build_hopper<D>(s.hopper) : build_box<D>(s.box);
  }
  if (s.periodic.any()) make_periodic(c, s.periodic);
  return c;
}
template Container<2> build_container(const EngineSettings&);
template Container<3> build_container(const EngineSettings&);

// How far beyond the cut-off (in the separation) a pair's bond may hold, for the largest
// particle (σ = 1: R* = 1/4), and a wall contact's, in h (mirror: r = 2h, R* = R_i/2; plane:
// r = h, R* = R_i) over every wall material.
namespace {
double pair_bond_reach(const EngineSettings& s) {
  const HertzLaw* hertz = std::get_if<HertzLaw>(&s.law);
  return cohesion::bond_reach(s.cohesion, s.particle_pair, 0.25, hertz ? hertz->modulus : 0.0);
}
// The ghost layer's and the images' thickness: the largest cut-off (σ = 1) plus the skin and a
// bond's reach.
double ghost_reach(const EngineSettings& s) { return cutoff_ratio(s.law) + s.skin + pair_bond_reach(s); }
double wall_bond_reach(const EngineSettings& s) {
  const HertzLaw* hertz = std::get_if<HertzLaw>(&s.law);
  const bool mirror = s.conventions.wall == WallModel::mirror;
  double reach = 0.0;
  auto widen = [&](const MaterialPair& m) {
    reach = std::max(reach, cohesion::bond_reach(s.cohesion, m, mirror ? 0.25 : 0.5, hertz ? hertz->modulus : 0.0));
  };
  widen(s.wall_pair);
  for (const MaterialPair& m : s.surface_pairs) widen(m);
  return mirror ? 0.5 * reach : reach;
}
}  // namespace

template <int D>
void configure_neighbor_grid(NeighborList<D>& list, const EngineSettings& settings, const Container<D>& container) {
  // The grid covers the container, the fall below the outlet (grid_bottom) and room above the
  // top (a lattice release, bouncing); its cells fit the largest particle (σ = 1) ever inserted.
  // Across a periodic boundary it reaches as far as the images do.
  Vec<D> lower = container.lower, upper = container.upper;
  for (int k = 0; k < D - 1; ++k) {
    const double margin = container.periodic.along[k] ? std::max(1.0, ghost_reach(settings)) : 1.0;
    lower[k] -= margin;
    upper[k] += margin;
  }
  lower[D - 1] = settings.grid_bottom;
  upper[D - 1] = std::max(container.top(), settings.grid_top) + 10.0;
  list.configure(lower, upper, cutoff_ratio(settings.law), settings.skin, pair_bond_reach(settings));
  list.keep_rolling_history(std::visit([](const auto& model) { return model.kHistory; }, settings.rolling));
  list.keep_bonds(std::visit([](const auto& model) { return model.kBond; }, settings.cohesion));
}
template void configure_neighbor_grid(NeighborList<2>&, const EngineSettings&, const Container<2>&);
template void configure_neighbor_grid(NeighborList<3>&, const EngineSettings&, const Container<3>&);

template <int D>
Engine<D>::Engine(const EngineSettings& settings, const Communicator& comm)
    : settings_(settings), container_(build_container<D>(settings)),
      // Slabs cut over the container.
      domain_(comm, 0.0, container_.top(), ghost_reach(settings), settings.rebalance_threshold, container_.periodic) {
  // A particle must meet only one image of another: the period at least twice the reach.
  const double reach = ghost_reach(settings);
  for (int k = 0; k < D - 1; ++k)
    if (container_.periodic.along[k] && container_.periodic.period[k] < 2.0 * reach)
      throw InputError(fmt::format("periodic.{}: the period {:.4g} (the container's extent along {}) must be at least "
                                   "twice the neighbour reach {:.4g} (the cut-off, contact.skin and a bond's reach)",
                                   k == 0 ? "x" : "y", container_.periodic.period[k], k == 0 ? "x" : "y", reach));
  for (int k = 0; k < D; ++k) gravity_[k] = settings.gravity.size() == D ? settings.gravity[k] : 0.0;
  if (settings.gravity.size() != D) gravity_[D - 1] = -1.0;
  cutoff_ratio_ = hopperdem::cutoff_ratio(settings.law);
  wall_bond_reach_ = wall_bond_reach(settings);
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
  // The container holds the walls now; the triangles they were built from are the experiment's.
  settings_.mesh_surfaces = {};
  set_up_moving_walls();
}

template <int D>
void Engine<D>::add_particle(ParticleId id, const Vec<D>& position, const Vec<D>& velocity,
                             const Spin<D>& angular_velocity, double diameter, int species,
                             std::optional<double> inserted, bool fixed) {
  domain_.drop_ghosts(particles_);  // found anew at the rebuild this asks for
  particles_.add(id, position, velocity, angular_velocity, diameter, inserted.value_or(time_), species);
  if (fixed) particles_.fix(particles_.size() - 1);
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
  if (!motions_.empty()) move_walls();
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
void Engine<D>::update_neighbors() {
  // Every rank rebuilds when any must: the ghosts and migration go with the rebuild. A moving
  // wall counts as a particle does: the wall candidates hold for half a skin of its travel.
  const bool rebuild = domain_.comm().any(neighbors_.needs_rebuild(particles_, threads_, owned())) ||
                       wall_travel_since_rebuild_ > 0.5 * neighbors_.skin();
  if (rebuild) {
    wall_travel_since_rebuild_ = 0.0;
    rebuild_neighbors(settings_.sort_interval > 0 && neighbors_.rebuilds() % settings_.sort_interval == 0);
  } else {
    if (domain_.holds_ghosts()) domain_.update_ghosts(particles_);
    neighbors_.update_contacts(particles_, threads_);
  }
}

// Over MPI ranks: particles to their owners first, then back inside a periodic container's
// period, then (optionally) the re-ordering, then the ghosts and images. The re-ordering along
// the cell grid puts neighbours close in memory; histories are keyed by id and survive it.
template <int D>
void Engine<D>::rebuild_neighbors(bool sort) {
  if (domain_.active()) domain_.redistribute(particles_, neighbors_);
  else domain_.drop_ghosts(particles_);  // a periodic container's images
  domain_.wrap(particles_);
  if (sort) sort_particles();
  if (domain_.holds_ghosts()) domain_.build_ghosts(particles_);
  neighbors_.rebuild(particles_, cutoff_ratio_, threads_, owned(), domain_.images(particles_));
}

// Velocity Verlet half-kick for translation and rotation (SPEC §3.4, eqs 7–8).
template <int D>
void Engine<D>::half_kick() {
  const double half_dt = 0.5 * settings_.step;
  Particles<D>& p = particles_;
  const std::size_t n = owned();  // ghosts move with their owners
  parallel_for(threads_, n, [&](std::size_t i) {
    p.velocity[i] += (half_dt * p.inverse_mass[i]) * p.force[i];
    p.angular_velocity[i] += (half_dt * p.inverse_inertia[i]) * p.torque[i];
  });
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
  parallel_for(threads_, n, [&](std::size_t i) { p.position[i] += dt * p.velocity[i]; });
}

template <int D>
void Engine<D>::compute_forces() {
  Particles<D>& p = particles_;
  const std::size_t n = p.size();
  parallel_for(threads_, n, [&](std::size_t i) {
    p.force[i] = p.mass[i] * gravity_;
    p.torque[i] = Spin<D>{};
  });
  for (std::size_t i = domain_.first_image(p); i < n; ++i) p.force[i] = Vec<D>{};  // an image's forces go to its particle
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
  auto t0 = Clock::now();
  std::visit(
      [&]<class Law, class Tangential, class Rolling, class Cohesion>(const Law& law, const Tangential& tangential,
                                                                      const Rolling& rolling, const Cohesion& cohesion) {
        if constexpr (kCombines<Cohesion, Law>) pair_forces(law, tangential, rolling, cohesion);
      },
      settings_.law, settings_.tangential, settings_.rolling, settings_.cohesion);
  domain_.add_image_forces(p);
  join_records();
  stage_times_.pair_forces += seconds_since(t0);
  t0 = Clock::now();
  wall_pass();
  join_records();
  if (!external_forces_.empty()) add_external_forces();
  stage_times_.wall_forces += seconds_since(t0);
  counters_ = {};
  for (const auto& c : thread_counters_) counters_.merge(c);
  damping_limited_total_ += counters_.damping_limited;
}

template <int D>
void Engine<D>::set_external_force(ParticleId id, const Vec<D>& force) {
  auto at = std::lower_bound(external_forces_.begin(), external_forces_.end(), id,
                             [](const auto& entry, ParticleId key) { return entry.first < key; });
  const bool known = at != external_forces_.end() && at->first == id;
  if (norm2(force) == 0.0) {
    if (known) external_forces_.erase(at);
  } else if (known) {
    at->second = force;
  } else {
    external_forces_.insert(at, {id, force});
  }
}

// After every contact's force, so a particle's sum is its contacts' in list order plus this.
template <int D>
void Engine<D>::add_external_forces() {
  Particles<D>& p = particles_;
  for (std::size_t i = 0; i < owned(); ++i) {
    auto at = std::lower_bound(external_forces_.begin(), external_forces_.end(), p.id[i],
                               [](const auto& entry, ParticleId key) { return entry.first < key; });
    if (at != external_forces_.end() && at->first == p.id[i]) p.force[i] += at->second;
  }
}

// One particle–particle contact of the pair list (SPEC §3), added through `sink`.
template <int D>
template <class Law, class Tangential, class Rolling, class Cohesion>
void Engine<D>::pair_contact(const Law& law, const Tangential& tangential, const Rolling& rolling,
                             const Cohesion& cohesion, std::size_t k, ForceSink<D>& sink, ContactCounters& counters,
                             std::vector<ContactRecord<D>>& records) {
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
  Spin<D> no_rolling_history{};
  Spin<D>& rolling_history = Rolling::kHistory ? neighbors_.contact_rolling()[k] : no_rolling_history;
  double no_bond = 0.0;
  double& bond = Cohesion::kBond ? neighbors_.contact_bond()[k] : no_bond;
  auto end_contact = [&] {  // its histories are deleted (SPEC §3.3)
    history = {};
    rolling_history = {};
    bond = 0.0;
  };
  if (r2 >= cutoff * cutoff && !(bond > 0.0)) {  // apart, and not bonded
    end_contact();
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
  ContactGeometry<D> geometry{normal,
                              r,
                              inverse_r,
                              {sigma, 0.5 * p.diameter[i] * p.diameter[j] * inverse_sum},  // R*
                              cutoff,
                              1.0 / (p.inverse_mass[i] + p.inverse_mass[j]),
                              velocity_i - velocity_j};
  if constexpr (Rolling::kTorque) {
    geometry.relative_spin = p.angular_velocity[i] - p.angular_velocity[j];
    geometry.rolling_radius = geometry.shape.reduced_radius;
    // q = (1/(m_i d_i²) + 1/(m_j d_j²))⁻¹, as the vector pass finds it
    const double di2 = p.diameter[i] * p.diameter[i], dj2 = p.diameter[j] * p.diameter[j];
    geometry.rolling_inertia = di2 * dj2 / (dj2 * p.inverse_mass[i] + di2 * p.inverse_mass[j]);
  }
  // A pair with a ghost (the other rank's particle) is counted and listed where its lower id
  // (i) is owned; its force is found on both ranks.
  const bool counted = i < owned();
  ContactCounters not_counted;
  const ContactResult<D> f = contact_force(law, tangential, rolling, cohesion, geometry, history, rolling_history, bond,
                                           material, settings_.step, counted ? counters : not_counted, conventions);
  if (!f.bonded) {  // the bond broke
    end_contact();
    return;
  }
  if constexpr (Rolling::kTorque) {  // T_i = a_i n × F_t + M_r, T_j = a_j n × F_t − M_r
    sink.add(i, f.force_on_i, cross(lever_i * normal, f.tangential) + f.rolling_torque);
    sink.add(j, -f.force_on_i, cross(lever_j * normal, f.tangential) - f.rolling_torque);
  } else {
    sink.add(i, f.force_on_i, cross(lever_i * normal, f.tangential));   // T_i = a_i n × F_t (SPEC §3.4)
    sink.add(j, -f.force_on_i, cross(lever_j * normal, f.tangential));  // T_j = a_j n × F_t
  }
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
// contacts are to be listed for a measurement or simulation.vector_pass is off; in mixed
// precision, through the mixed pass (pair_kernel_mixed.cpp).
template <int D>
template <class Law, class Tangential, class Rolling, class Cohesion>
void Engine<D>::pair_forces(const Law& law, const Tangential& tangential, const Rolling& rolling,
                            const Cohesion& cohesion) {
  Particles<D>& p = particles_;
  const std::size_t pairs = neighbors_.contact_pairs().size(), n = p.size();
  const bool vector = settings_.vector_pass && recording_ != Recording::all;
  // A step whose contacts are listed for a measurement goes through the double contact.
  const bool mixed = vector && settings_.precision == Precision::mixed;
  auto share = [&](std::size_t begin, std::size_t end, ForceSink<D> sink, ContactCounters& counters,
                   std::vector<ContactRecord<D>>& records) {
    if (!vector) {
      for (std::size_t k = begin; k < end; ++k)
        pair_contact(law, tangential, rolling, cohesion, k, sink, counters, records);
      return;
    }
    const PairPass<D> pass{particle_rows_.data(), neighbors_.contact_pairs().data(),
                           neighbors_.contact_history().data(), neighbors_.contact_rolling().data(),
                           neighbors_.contact_bond().data(), begin, end, owned(), law, tangential, rolling,
                           cohesion, settings_.particle_pair, settings_.conventions,
                           cutoff_ratio_, settings_.step, sink, &counters};
    if (mixed) mixed_pair_pass(pass);
    else vector_pair_pass(pass);
  };
  if (vector) {
    particle_rows_.resize(n);
    in_parallel(threads_, [&] {
      pack_rows(p, n * thread_index() / threads_, n * (thread_index() + 1) / threads_, particle_rows_.data());
    });
  }
  if (threads_ == 1) {
    share(0, pairs, {p.force.data(), p.torque.data()}, thread_counters_[0], thread_records_[0]);
    return;
  }
  // Which share touches each slot first, found again whenever the contact list changes.
  first_share_.update(neighbors_.contact_pairs(), n, threads_, neighbors_.contact_revision());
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
    add_deferred_in_share_order(deferred_, p.force.data(), p.torque.data(), n, t, threads_);
  }
}

template class Engine<2>;
template class Engine<3>;

}  // namespace hopperdem