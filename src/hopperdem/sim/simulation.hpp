#pragma once
// The engine: one time step as a list of named stages (SPEC §3.4 velocity Verlet), and the
// filling → settling → discharge experiment of SPEC §5 on one clock.
#include <array>
#include <chrono>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "hopperdem/contact/contact_force.hpp"
#include "hopperdem/contact/pair_kernel.hpp"
#include "hopperdem/geometry/container.hpp"
#include "hopperdem/io/archive.hpp"
#include "hopperdem/neighbor/neighbor_list.hpp"
#include "hopperdem/parallel/threads.hpp"
#include "hopperdem/particles/particles.hpp"
#include "hopperdem/sim/settings.hpp"

namespace hopperdem {

enum class Phase { fill, settle, discharge, done };
const char* phase_name(Phase phase);

struct DischargeEvent {
  ParticleId id;
  double time;
  double mass;
};

// Wall-clock seconds spent in each stage of the step (Box2D-style profile).
struct StageTimes {
  double neighbors = 0, pair_forces = 0, wall_forces = 0, integration = 0, bookkeeping = 0;
};

// One contact as the last force pass computed it, for measurements (recorded only when asked).
template <int D>
struct ContactRecord {
  bool wall;            // particle–wall (b is the patch index) or particle–particle (b is an id)
  ParticleId a;
  std::uint64_t b;
  Vec<D> point;         // contact point
  Vec<D> normal;        // unit, from a towards b (or the wall)
  Vec<D> force_on_a;    // total contact force on a
  double elastic_normal;  // F_N
  Vec<D> tangential;      // F_t on a
  Vec<D> displacement;    // δ_t after this step
  double displacement_limit;  // δ_max = δ_R δ_n
};

template <int D>
class Simulation {
public:
  explicit Simulation(const Settings& settings) : Simulation(settings, nullptr) {}
  // Restores a run from the state `save` wrote (a checkpoint), instead of starting it.
  Simulation(const Settings& settings, io::ArchiveReader& state) : Simulation(settings, &state) {}
  // Saves the whole state: particles, pair list with histories, wall histories and gate,
  // inserter and random generator, clock, bookkeeping. Restored, the run goes on bit for bit.
  void save(io::ArchiveWriter& archive) { transfer(archive); }

  // Adds a particle with the next free id unless `id` is given; returns its id.
  ParticleId add_particle(const Vec<D>& position, const Vec<D>& velocity, const Spin<D>& angular_velocity,
                          double diameter, ParticleId id = kNextId);

  void step();
  // Steps until `time` (or the experiment ends).
  void run_until(double time);

  // --- state ---
  const Settings& settings() const { return settings_; }
  const Particles<D>& particles() const { return particles_; }
  Particles<D>& particles() { return particles_; }
  const Container<D>& container() const { return container_; }
  const NeighborList<D>& neighbors() const { return neighbors_; }
  int threads() const { return threads_; }
  Phase phase() const { return phase_; }
  double time() const { return time_; }
  std::uint64_t step_count() const { return step_count_; }
  const Vec<D>& gravity() const { return gravity_; }

  // --- bookkeeping ---
  std::uint64_t inserted() const { return inserted_; }
  std::uint64_t insertion_shortfall() const { return insertion_shortfall_; }
  const std::vector<DischargeEvent>& discharge_events() const { return discharge_events_; }
  double discharged_mass() const { return discharged_mass_; }
  std::size_t particles_inside() const { return particles_.size() - discharged_not_removed_; }
  double inside_mass_at_open() const { return inside_mass_at_open_; }
  const ContactCounters& counters() const { return counters_; }
  // Which contacts the force passes list in contact_records() (for measurements): none, the
  // wall contacts only (wall stress), or all.
  enum class Recording { none, walls, all };
  void record_contacts(Recording what) { recording_ = what; }
  const std::vector<ContactRecord<D>>& contact_records() const { return records_; }
  std::uint64_t damping_limited_total() const { return damping_limited_total_; }
  std::uint64_t particle_steps() const { return particle_steps_; }
  const StageTimes& stage_times() const { return stage_times_; }
  const std::vector<std::string>& log() const { return log_; }
  double fill_end_time() const { return fill_end_time_; }

  // --- observers (read-only) ---
  double translational_kinetic_energy() const;
  double rotational_kinetic_energy() const;
  double gravitational_potential_energy() const;  // relative to height 0
  double elastic_energy() const;                  // stored in the normal springs

  static constexpr ParticleId kNextId = ~ParticleId{0};

private:
  void half_kick();
  void drift();
  Simulation(const Settings& settings, io::ArchiveReader* state);
  template <class Archive>
  void transfer(Archive& archive);
  void compute_forces();
  template <class Law, class Tangential>
  void pair_contact(const Law& law, const Tangential& tangential, std::size_t k, Vec<D>* force, Spin<D>* torque, ContactCounters& counters,
                    std::vector<ContactRecord<D>>& records);
  template <class Law, class Tangential>
  void pair_forces(const Law& law, const Tangential& tangential);
  void sort_particles();
  template <class Law, class Tangential>
  void wall_forces(const Law& law, const Tangential& tangential);
  void find_wall_candidates();
  void check_health() const;
  void count_and_remove_discharged();
  void advance_phase();
  void insert_burst();
  void place_lattice();
  void place_from_file();
  double bed_top() const;
  bool random_point_in_slab(double low, double high, double diameter, Vec<D>& x);
  Vec<D> random_velocity();
  void note(std::string message);

  Settings settings_;
  Container<D> container_;
  Particles<D> particles_;
  NeighborList<D> neighbors_;
  Vec<D> gravity_{};
  double cutoff_ratio_ = 1.0;

  Phase phase_ = Phase::fill;
  double time_ = 0.0;
  std::uint64_t step_count_ = 0;

  std::mt19937_64 random_;
  ParticleId next_id_ = 0;
  std::uint64_t inserted_ = 0;
  std::uint64_t insertion_shortfall_ = 0;
  double next_burst_time_ = 0.0;
  double burst_carry_ = 0.0;  // fractional particles owed by the rate
  double fill_end_time_ = -1.0;

  std::vector<DischargeEvent> discharge_events_;
  double discharged_mass_ = 0.0;
  std::size_t discharged_not_removed_ = 0;
  double inside_mass_at_open_ = 0.0;
  std::vector<char> removal_flags_;
  // The particles low enough to cross the outlet plane before the next neighbour rebuild, in
  // slot order, as of pair-list revision outlet_candidates_revision_.
  std::vector<std::uint32_t> outlet_candidates_;
  std::uint64_t outlet_candidates_revision_ = ~std::uint64_t{0};
  // per particle, the wall patches it may touch (bit w: patch w), as of pair-list revision
  // wall_candidates_revision_ (a rebuild or a removal)
  std::vector<std::uint64_t> wall_candidates_;
  std::vector<std::uint32_t> near_wall_;  // the particles with any, in order
  std::uint64_t wall_candidates_revision_ = ~std::uint64_t{0};

  ContactCounters counters_;
  Recording recording_ = Recording::none;
  std::vector<ContactRecord<D>> records_;

  // threads: each has its own force buffers (pair loop), counters and records, merged in
  // thread order so that a run is reproducible for a given thread count
  int threads_ = 1;
  std::vector<ParticleRows> particle_rows_;  // the vector pair pass's copy of the particles
  std::vector<ContactBatch<D>> wall_batches_;  // a thread's particle–wall contacts for the vector kernel
  std::vector<std::vector<Vec<D>>> thread_force_;
  std::vector<std::vector<Spin<D>>> thread_torque_;
  // The slots each thread's share of the contact list touches, [first, last] (first > last: none),
  // as of contact-list revision share_windows_revision_: only these of its buffers are used.
  struct SlotWindow {
    std::size_t first = std::numeric_limits<std::size_t>::max(), last = 0;
  };
  std::vector<SlotWindow> share_windows_;
  std::uint64_t share_windows_revision_ = ~std::uint64_t{0};
  std::vector<ContactCounters> thread_counters_;
  std::vector<std::vector<ContactRecord<D>>> thread_records_;
  std::uint64_t damping_limited_total_ = 0;
  std::uint64_t particle_steps_ = 0;
  StageTimes stage_times_;
  std::vector<std::string> log_;
};

// The run's container, and its neighbour grid (which refuses a grid too large to index).
template <int D>
Container<D> build_container(const Settings& settings);
template <int D>
void configure_neighbor_grid(NeighborList<D>& list, const Settings& settings, const Container<D>& container);

// Largest stable Δt for these settings (SPEC §5 and PHYSICS §4): stability_factor ·
// √(m_eff/k_max), with k_max the stiffness at the larger of the design load and the
// overlap an impact at the fastest expected speed reaches. `detail` receives how.
double time_step_limit(const Settings& settings, std::string* detail = nullptr);

}  // namespace hopperdem
