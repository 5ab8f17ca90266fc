#include "hopperdem/sim/simulation.hpp"
#include "hopperdem/sim/time_step.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "hopperdem/geometry/mesh.hpp"
#include "hopperdem/errors.hpp"

namespace hopperdem {

const char* phase_name(Phase phase) {
  switch (phase) {
    case Phase::fill: return "fill";
    case Phase::settle: return "settle";
    case Phase::discharge: return "discharge";
    case Phase::done: return "done";
  }
  return "?";
}

namespace {

using Clock = std::chrono::steady_clock;
constexpr double kInfinity = std::numeric_limits<double>::infinity();

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

}  // namespace

EngineSettings engine_settings(const Settings& s) {
  EngineSettings engine = s;  // the engine's part
  engine.grid_bottom = -s.removal_depth - 2.0;
  engine.grid_top = s.fill.method == FillMethod::lattice ? lattice_top_height(s) : 0.0;
  engine.step_limit = time_step_limit(s);
  return engine;
}

template <int D>
Simulation<D>::Simulation(const Settings& settings, io::ArchiveReader* state, const Communicator& comm)
    : settings_(settings), engine_(engine_settings(settings), comm), random_(settings.seed) {
  if (state) {
    transfer(*state);
    return;
  }
  if (settings.chute.enabled() && settings.chute.base == ChuteBase::rough) place_rough_base();
  if (settings.fill.method == FillMethod::lattice) place_lattice();
  if (settings.fill.method == FillMethod::file) place_from_file();
  engine_.start();
  advance_phase();
}

// The experiment's state, then the engine's: once, for save and restore.
template <int D>
template <class Archive>
void Simulation<D>::transfer(Archive& archive) {
  archive.bounded(phase_, static_cast<std::uint32_t>(Phase::done) + 1);
  std::string generator;
  if constexpr (!Archive::loading) {
    std::ostringstream out;
    out << random_;
    generator = out.str();
  }
  archive(generator);
  if constexpr (Archive::loading) {
    std::istringstream in(generator);
    in >> random_;
    if (!in) archive.fail("random generator state");
  }
  archive(next_id_);
  archive(inserted_);
  archive(inserted_by_species_);
  archive(insertion_shortfall_);
  archive(next_burst_time_);
  archive(burst_carry_);
  archive(fill_end_time_);
  archive(put_off_);
  archive(moving_);
  archive(next_move_time_);
  archive(clogs_);
  archive(flow_restarted_);
  archive(discharged_at_restart_);
  archive(next_clog_check_);
  archive(discharge_events_);
  archive(discharged_mass_);
  archive(discharged_not_removed_);
  archive(inside_mass_at_open_);
  archive(bookkeeping_seconds_);
  archive(particle_steps_);
  archive(log_);
  engine_.transfer(archive);
  if constexpr (Archive::loading) {
    const std::size_t held = count_particles();
    if (discharged_not_removed_ > held) archive.fail("more particles below the outlet than particles");
    particles_inside_ = held - discharged_not_removed_;
  }
}

template <int D>
void Simulation<D>::note(std::string message) {
  log_.push_back(fmt::format("t={:.3f}: {}", time(), message));
}

template <int D>
ParticleId Simulation<D>::add_particle(const Vec<D>& position, const Vec<D>& velocity, const Spin<D>& angular_velocity,
                                       double diameter, ParticleId id, int species, bool fixed) {
  if (id == kNextId) id = next_id_;
  next_id_ = std::max(next_id_, id + 1);
  // Every rank is given every particle; the one whose slab holds it adds it.
  if (engine_.owns(position))
    engine_.add_particle(id, position, velocity, angular_velocity, diameter, species, std::nullopt, fixed);
  ++inserted_;
  if (inserted_by_species_.size() <= static_cast<std::size_t>(species)) inserted_by_species_.resize(species + 1, 0);
  ++inserted_by_species_[species];
  ++particles_inside_;
  return id;
}

// The engine's step, then the experiment's bookkeeping between steps.
template <int D>
void Simulation<D>::step() {
  engine_.step();
  const auto t0 = Clock::now();
  const std::size_t held = count_particles();
  particle_steps_ += held;
  const std::size_t removed = count_and_remove_discharged();
  particles_inside_ = held - removed - discharged_not_removed_;
  advance_phase();
  bookkeeping_seconds_ += seconds_since(t0);
}

template <int D>
void Simulation<D>::run_until(double time) {
  // Half a step of slack so round-off in the clock never costs or adds a step.
  while (phase_ != Phase::done && this->time() < time - 0.5 * settings_.step) step();
}

template <int D>
OutputState<D> Simulation<D>::output_state(bool particles, bool contacts) {
  // One rank's particles as they lie, unless a periodic container's images follow them.
  if (engine_.ranks() == 1 && engine_.owned() == engine_.particles().size())
    return {time(), engine_.particles(), engine_.contact_records(), engine_.counters()};
  gathered_particles_ = {};
  gathered_records_.clear();
  if (particles) gathered_particles_ = engine_.gather_particles();
  if (contacts) gathered_records_ = engine_.gather_contact_records();
  return {time(), gathered_particles_, gathered_records_, engine_.global_counters()};
}

template <int D>
StageTimes Simulation<D>::stage_times() const {
  StageTimes times = engine_.stage_times();
  times.bookkeeping += bookkeeping_seconds_;
  return times;
}

// ---------------------------------------------------------------- the experiment
template <int D>
std::size_t Simulation<D>::count_and_remove_discharged() {
  if (!engine_.container().has_outlet() || phase_ != Phase::discharge) return 0;
  Particles<D>& p = engine_.particles();
  // Until the next rebuild every particle stays within half the skin of where the list was
  // built, so within the skin of where it is now: only those now below the skin can cross.
  // Each rank counts its own particles (not its ghosts).
  if (outlet_candidates_revision_ != engine_.neighbors().revision()) {
    outlet_candidates_.clear();
    for (std::size_t i = 0; i < engine_.owned(); ++i)
      if (p.position[i][D - 1] < engine_.neighbors().skin()) outlet_candidates_.push_back(static_cast<std::uint32_t>(i));
    outlet_candidates_revision_ = engine_.neighbors().revision();
  }
  bool any_removed = false;
  std::vector<DischargeEvent> crossed;
  std::uint64_t removed_discharged = 0;
  for (const std::uint32_t i : outlet_candidates_) {
    const double h = p.position[i][D - 1];
    if (!p.discharged[i] && h < 0.0) {  // first crossing of the outlet plane (SPEC §5.3)
      p.discharged[i] = 1;
      crossed.push_back({p.id[i], time(), p.mass[i], p.inserted[i], p.species[i]});
    }
    if (h < -settings_.removal_depth) {
      if (!any_removed) removal_flags_.assign(p.size(), 0);
      removal_flags_[i] = 1;
      any_removed = true;
      removed_discharged += p.discharged[i] ? 1 : 0;
    }
  }
  if (any_removed) engine_.remove_flagged(removal_flags_);
  // The step's crossings of every rank, by id: the same list for any number of ranks.
  crossed = engine_.gathered(crossed);
  removed_discharged = engine_.global_sum(removed_discharged);
  std::sort(crossed.begin(), crossed.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
  for (const DischargeEvent& e : crossed) {
    ++discharged_not_removed_;
    discharged_mass_ += e.mass;
    discharge_events_.push_back(e);
  }
  discharged_not_removed_ -= removed_discharged;
  return removed_discharged;  // a particle is counted out before (or when) it is removed
}

template <int D>
std::size_t Simulation<D>::count_particles() const {
  return engine_.global_count();
}

template <int D>
void Simulation<D>::advance_phase() {
  const Phase before = phase_;
  if (phase_ == Phase::fill) {
    if (settings_.fill.method == FillMethod::gradual && inserted_ < static_cast<std::uint64_t>(settings_.count) &&
        time() + 0.5 * settings_.step >= next_burst_time_ && time() < settings_.open)
      insert_burst();
    if (inserted_ >= static_cast<std::uint64_t>(settings_.count)) {
      phase_ = Phase::settle;
      fill_end_time_ = time();
      note(fmt::format("filling complete: {} particles inserted", inserted_));
    } else if (time() + 0.5 * settings_.step >= settings_.open) {
      phase_ = Phase::settle;
      fill_end_time_ = time();
      note(fmt::format("warning: filling incomplete at t_open: {} of {} particles inserted; raise fill.rate or "
                       "time.open",
                       inserted_, settings_.count));
    }
  }
  if (phase_ == Phase::settle && time() + 0.5 * settings_.step >= settings_.open) {
    phase_ = Phase::discharge;
    bool gate = false;
    for (auto& patch : engine_.container().patches)  // a mesh's gate is many triangles
      if (patch.is_gate) {
        gate = true;
        if (settings_.gate_speed <= 0.0) patch.active = false;
      }
    if (gate && settings_.gate_speed > 0.0) {
      Vec<D> velocity{};
      for (int k = 0; k < D; ++k) velocity[k] = settings_.gate_speed * settings_.gate_direction[k];
      engine_.slide_gate(velocity);
    }
    inside_mass_at_open_ += engine_.global_mass();
    flow_restarted_ = time();
    const std::size_t held = count_particles();  // of every rank, as the energy is
    const double per_particle = held == 0 ? 0.0 : translational_kinetic_energy() / static_cast<double>(held);
    note(fmt::format("{}: kinetic energy per particle {:.3g} mg\u03c3",
                     !gate ? "t_open reached" : settings_.gate_speed > 0.0 ? "gate sliding out" : "gate opened",
                     per_particle));
    if (per_particle > 0.01 && !settings_.chute.enabled())  // a chute flows by design
      note("warning: the bed is not near-static at t_open (kinetic energy per particle > 0.01 mg\u03c3); "
           "consider a later time.open");
  }
  if (phase_ == Phase::discharge) {
    if (settings_.clogging.enabled) check_for_clog();
    else check_for_arch();
    if (!moving_.empty() && time() + 0.5 * settings_.step >= next_move_time_) {
      next_move_time_ = time() + settings_.fill.interval;  // those without room try again then
      moving_ = place_in_slab(moving_, 0);
    }
    if (settings_.fill.feed && time() + 0.5 * settings_.step >= next_burst_time_) {
      next_burst_time_ = std::max(next_burst_time_, time());  // the feed starts at t_open, not where filling stopped
      insert_burst();
    }
    if (time() + 0.5 * settings_.step >= settings_.stop) {
      phase_ = Phase::done;
      note("t_stop reached");
    } else if (engine_.container().has_outlet() && particles_inside() == 0 && moving_.empty()) {
      phase_ = Phase::done;
      note("hopper empty");
    } else if (arch_ && settings_.stop_on_arch) {  // nothing more will happen
      phase_ = Phase::done;
    } else if (settings_.clogging.clogs > 0 && clogs_.size() >= static_cast<std::size_t>(settings_.clogging.clogs)) {
      phase_ = Phase::done;
      note(fmt::format("clogging.clogs = {} clogs recorded", clogs_.size()));
    }
  }
  if (phase_ != before && before == Phase::fill && insertion_shortfall_ > 0)
    note(fmt::format("{}{} insertions found no room in the slab and waited for a later burst (fill.rate against "
                     "fill.thickness and fill.initial_speed)",
                     inserted_ < static_cast<std::uint64_t>(settings_.count) ? "warning: " : "", insertion_shortfall_));
}

// Highest centre among the particles that have come to rest on the bed.
template <int D>
double Simulation<D>::bed_top() const {
  return engine_.highest_centre(settings_.fill.bed_speed);
}

template <int D>
Vec<D> Simulation<D>::random_velocity() {
  std::uniform_real_distribution<double> component(-settings_.fill.random_speed, settings_.fill.random_speed);
  Vec<D> v;
  for (int k = 0; k < D; ++k) v[k] = component(random_);
  if (const double g = norm(engine_.gravity()); g > 0.0) v += settings_.fill.initial_speed / g * engine_.gravity();
  return v;
}

template <int D>
typename Simulation<D>::MeshWalls Simulation<D>::mesh_walls(double low, double high) const {
  if constexpr (D == 3)
    if (engine_.container().kind == ContainerKind::mesh) return SlabWalls(engine_.container(), low, high, engine_.cutoff_ratio());
  return {};
}

template <int D>
bool Simulation<D>::within_mesh(const MeshWalls& walls, const Vec<D>& x, double diameter) const {
  if constexpr (D == 3)
    if (walls) return walls->admits(x, 0.5 * engine_.cutoff_ratio() * diameter);
  return true;
}

template <int D>
bool Simulation<D>::random_point_in_slab(double low, double high, double diameter, Vec<D>& x) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double h = low + (high - low) * unit(random_);
  const double margin = 0.5 * engine_.cutoff_ratio() * diameter;  // clear of the walls' reach
  // A central feed narrows the slab about the axis (a mesh's: about the middle of its bounds).
  const double feed = settings_.fill.feed_width > 0.0 ? 0.5 * settings_.fill.feed_width - margin : kInfinity;
  if (engine_.container().kind == ContainerKind::mesh) {  // within the walls' bounds (SlabWalls decides)
    const Container<D>& c = engine_.container();
    for (int k = 0; k < D - 1; ++k)
      x[k] = c.periodic.along[k] && !(feed < kInfinity) ? c.lower[k] + (c.upper[k] - c.lower[k]) * unit(random_)  // no walls
             : feed < kInfinity ? 0.5 * (c.lower[k] + c.upper[k]) + std::min(0.5 * (c.upper[k] - c.lower[k]) - margin, feed) *
                                                                     (2.0 * unit(random_) - 1.0)
                              : c.lower[k] + margin + (c.upper[k] - c.lower[k] - 2.0 * margin) * unit(random_);
  } else if (engine_.container().kind == ContainerKind::box) {
    for (int k = 0; k < D - 1; ++k) {
      const bool walled = !engine_.container().periodic.along[k];
      const double half = std::min(
          0.5 * (k == 0 ? engine_.container().box.width : engine_.container().box.depth) - (walled ? margin : 0.0), feed);
      if (half <= 0.0) return false;
      x[k] = half * (2.0 * unit(random_) - 1.0);
    }
  } else {
    // The walls' reach is along their normal: against a converging wall at alpha from the
    // vertical, margin / cos(alpha) across (a horizontal margin let a 60° cone's new particles
    // start 0.2 sigma deep in its wall, and blow up).
    const ContainerGeometry& g = engine_.container().geometry;
    const double across = low < g.transition_height ? margin / std::cos(g.half_angle * std::numbers::pi / 180.0) : margin;
    const double half = std::min(engine_.container().half_width_at(low) - across, feed);
    if (half <= 0.0) return false;
    if constexpr (D == 2) {
      x[0] = half * (2.0 * unit(random_) - 1.0);
    } else {  // uniform over the disc
      const double radius = half * std::sqrt(unit(random_));
      const double angle = 2.0 * std::numbers::pi * unit(random_);
      x[0] = radius * std::cos(angle);
      x[1] = radius * std::sin(angle);
    }
  }
  x[D - 1] = h;
  return true;
}

// Gradual filling (SPEC §5.1): a burst of particles at random non-overlapping positions in a
// slab that follows the free surface, never above the hopper top.
template <int D>
void Simulation<D>::insert_burst() {
  const FillSettings& fill = settings_.fill;
  next_burst_time_ += fill.interval;
  burst_carry_ += fill.rate * fill.interval;
  // Filling: up to `count` inserted; feeding (fill.feed, after t_open): up to `count` inside.
  const auto count = static_cast<std::uint64_t>(settings_.count);
  const std::uint64_t remaining = phase_ == Phase::discharge ? count - std::min<std::uint64_t>(count, particles_inside())
                                                             : count - inserted_;
  const auto wanted = std::min<std::uint64_t>(static_cast<std::uint64_t>(burst_carry_), remaining);
  burst_carry_ -= static_cast<double>(wanted);

  const std::size_t kept = std::min<std::size_t>(wanted, put_off_.size());
  const std::vector<Waiting> retried(put_off_.begin(), put_off_.begin() + kept);
  put_off_.erase(put_off_.begin(), put_off_.begin() + kept);
  const std::vector<Waiting> unplaced = place_in_slab(retried, wanted - kept);
  insertion_shortfall_ += unplaced.size();
  put_off_.insert(put_off_.begin(), unplaced.begin(), unplaced.end());
}

template <int D>
std::vector<typename Simulation<D>::Waiting> Simulation<D>::place_in_slab(const std::vector<Waiting>& waiting,
                                                                          std::uint64_t new_ones) {
  const FillSettings& fill = settings_.fill;
  const double ceiling = engine_.container().top() - 0.5 * engine_.cutoff_ratio();
  const double high = fill.slab == SlabPlacement::surface ? std::min(bed_top() + fill.gap + fill.thickness, ceiling)
                                                          : ceiling;
  const double low = std::max(high - fill.thickness, 0.5 * engine_.cutoff_ratio());

  // Everything the new particles could touch: the slab and one reach around it, of every
  // rank (each draws the same numbers and so places the same particles; the owner adds it).
  using Nearby = typename Engine<D>::Sphere;
  const std::vector<Nearby> nearby = engine_.spheres_between(low - engine_.cutoff_ratio(), high + engine_.cutoff_ratio());
  struct Placed {
    Vec<D> position;
    Waiting particle;
  };
  std::vector<Placed> placed;
  std::vector<Waiting> unplaced;
  const MeshWalls walls = mesh_walls(low, high);
  const Periodicity<D>& periodic = engine_.container().periodic;
  for (std::uint64_t n = 0; n < waiting.size() + new_ones; ++n) {
    const Waiting particle = n < waiting.size() ? waiting[n] : Waiting{settings_.sizes.draw(random_), kNextId, 0.0};
    const double diameter = particle.size.diameter;
    bool ok = false;
    Vec<D> x{};
    for (int attempt = 0; attempt < fill.max_tries && !ok; ++attempt) {
      if (!random_point_in_slab(low, high, diameter, x)) break;
      if (!within_mesh(walls, x, diameter)) continue;
      auto clear = [&](const Vec<D>& other, double other_diameter) {  // across a periodic seam too
        const double reach = 0.5 * engine_.cutoff_ratio() * (diameter + other_diameter);
        return norm2(periodic.nearest(other - x)) >= reach * reach;
      };
      ok = std::all_of(nearby.begin(), nearby.end(), [&](const Nearby& q) { return clear(q.position, q.diameter); }) &&
           std::all_of(placed.begin(), placed.end(),
                       [&](const Placed& q) { return clear(q.position, q.particle.size.diameter); });
    }
    if (ok) placed.push_back({x, particle});
    else unplaced.push_back(particle);
  }
  for (const Placed& q : placed) {
    const SizeDistribution::Draw& size = q.particle.size;
    const Vec<D> velocity = random_velocity();
    if (q.particle.id == kNextId) {
      add_particle(q.position, velocity, Spin<D>{}, size.diameter, kNextId, size.species);
    } else {  // an arch's particle back on the bed: the same particle, not one more inserted
      if (engine_.owns(q.position))
        engine_.add_particle(q.particle.id, q.position, velocity, Spin<D>{}, size.diameter, size.species,
                             q.particle.inserted);
      ++particles_inside_;
    }
  }
  return unplaced;
}

template <int D>
bool Simulation<D>::in_arch_region(const Vec<D>& x) const {
  const double orifice = *engine_.container().geometry.orifice_width;
  const double edge = 0.5 * orifice + settings_.clogging.arch_margin, top = orifice + settings_.clogging.arch_margin;
  return x[D - 1] >= 0.0 && x[D - 1] < top && lateral_distance2<D>(x) < edge * edge;
}

template <int D>
double Simulation<D>::flow_stopped() const {
  return std::max(flow_restarted_, discharge_events_.empty() ? 0.0 : discharge_events_.back().time);
}

// The flow has arrested over an arch: nothing out for the quiet time, the bed at rest and
// particles over the opening that span it (find_arch, sim/arch.hpp). The arch's region: within
// the margin of the opening's edge and below B plus the margin (an arch rises about B/2 over
// the opening).
template <int D>
std::optional<ArchShape> Simulation<D>::arrested_over_arch(std::vector<RegionParticle>& region) {
  const ClogSettings& c = settings_.clogging;
  if (time() - flow_stopped() < c.quiet_time || time() < next_clog_check_) return std::nullopt;
  next_clog_check_ = time() + 0.05 * c.quiet_time;  // each look costs a pass over the particles
  const std::size_t held = count_particles();
  if (held == 0 || translational_kinetic_energy() / static_cast<double>(held) >= c.kinetic_energy) return std::nullopt;
  const Particles<D>& p = engine_.particles();
  region.clear();
  for (std::size_t i = 0; i < engine_.owned(); ++i)
    if (in_arch_region(p.position[i])) region.push_back({p.id[i], p.diameter[i], p.species[i], p.inserted[i], p.position[i]});
  region = engine_.gathered(region);  // every rank decides (and places them) alike
  std::sort(region.begin(), region.end(), [](const RegionParticle& a, const RegionParticle& b) { return a.id < b.id; });
  return find_arch<D>(region, *engine_.container().geometry.orifice_width);
}

// A clog (settings clogging.*): the flow arrested over an arch. The arch's region goes to the
// top of the bed, and the next avalanche starts.
template <int D>
void Simulation<D>::check_for_clog() {
  const double stopped = flow_stopped();
  std::vector<RegionParticle> arch;
  if (!arrested_over_arch(arch)) return;
  const Particles<D>& p = engine_.particles();
  removal_flags_.assign(p.size(), 0);
  for (std::size_t i = 0; i < engine_.owned(); ++i) removal_flags_[i] = in_arch_region(p.position[i]) ? 1 : 0;
  engine_.remove_flagged(removal_flags_);
  clogs_.push_back({stopped, time(), discharge_events_.size() - discharged_at_restart_, arch.size()});
  for (const RegionParticle& m : arch) moving_.push_back({{m.diameter, m.species}, m.id, m.inserted});
  particles_inside_ -= arch.size();
  flow_restarted_ = time();
  discharged_at_restart_ = discharge_events_.size();
  next_move_time_ = time();
}

// In an ordinary run (clogging disabled), the arch that arrested the flow with particles still
// inside (a cohesive powder's over a wide outlet, or a free-flowing clog): recorded once, after
// which the run ends unless discharge.stop_on_arch = false. Analytic hoppers only (a mesh's
// opening may lie off the axis, and its gate slides).
template <int D>
void Simulation<D>::check_for_arch() {
  if (arch_ || particles_inside_ == 0 || engine_.container().kind != ContainerKind::hopper ||
      !engine_.container().geometry.orifice_width)
    return;
  const double stopped = flow_stopped();
  std::vector<RegionParticle> region;
  std::optional<ArchShape> shape = arrested_over_arch(region);
  if (!shape) return;
  arch_ = ArchEvent{time(), stopped, particles_inside_, std::move(*shape)};
  const ArchShape& a = arch_->shape;
  note(fmt::format("the flow stopped at t={:.3f} over an arch of {} particles (span {:.3g}\u03c3, crown {:.3g}\u03c3 over "
                   "the outlet), {} particles inside{}",
                   stopped, a.particles.size(), a.span, a.height, particles_inside_,
                   settings_.stop_on_arch ? ": the run ends (discharge.stop_on_arch)" : ""));
}


template class Simulation<2>;
template class Simulation<3>;

}  // namespace hopperdem
