#pragma once
// The engine: particles in a container, advanced one time step at a time as a list of named
// stages (SPEC §3.4 velocity Verlet): neighbour list, pair and wall forces, integration. It
// knows nothing of filling, gates or outlets; the experiment (sim/simulation.hpp) is a layer
// above it, and so are the MPI ranks, mesh walls and the Python module as they come.
#include <chrono>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "hopperdem/contact/contact_force.hpp"
#include "hopperdem/contact/pair_kernel.hpp"
#include "hopperdem/geometry/container.hpp"
#include "hopperdem/geometry/patch_grid.hpp"
#include "hopperdem/io/archive.hpp"
#include "hopperdem/neighbor/neighbor_list.hpp"
#include "hopperdem/parallel/share_order.hpp"
#include "hopperdem/parallel/threads.hpp"
#include "hopperdem/particles/particles.hpp"
#include "hopperdem/sim/domain.hpp"
#include "hopperdem/sim/settings.hpp"

namespace hopperdem {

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

// The run's container, and its neighbour grid (which refuses a grid too large to index).
template <int D>
Container<D> build_container(const EngineSettings& settings);
template <int D>
void configure_neighbor_grid(NeighborList<D>& list, const EngineSettings& settings, const Container<D>& container);

template <int D>
class Engine {
public:
  static constexpr int kDimension = D;
  // Spread over the ranks of `comm` (one rank: all particles here).
  explicit Engine(const EngineSettings& settings, const Communicator& comm = Communicator::world());

  // Adds a particle at rest from contacts (gravity is its first force) with the id and the
  // mixture's species given, inserted now unless `inserted` says when (a particle moved); a
  // fixed one is held where it is, at rest (Particles::fix).
  void add_particle(ParticleId id, const Vec<D>& position, const Vec<D>& velocity, const Spin<D>& angular_velocity,
                    double diameter, int species = 0, std::optional<double> inserted = {}, bool fixed = false);
  // Removes the particles flagged (`remove[i]` set: slot i goes), keeping the others' order.
  void remove_flagged(const std::vector<char>& remove);
  // The forces of the configuration as it stands: the first half-kick needs them.
  void start();
  // At t_open: a mesh's gate slides out at `velocity`, switched off once it has moved its own
  // width along it (its triangles move with the step; contacts feel the wall's velocity).
  void slide_gate(const Vec<D>& velocity);
  // The walls' prescribed motions from now on, in place of the settings' (each from its start
  // as built, at the engine's time); the wall candidates are found anew at the next step.
  void set_wall_motions(std::vector<NamedMotion> motions);
  const std::vector<NamedMotion>& wall_motions() const { return settings_.wall_motions; }
  // The named wall translated at `velocity` from now on, from where its motion has brought it
  // (Python's Engine.move_wall); InputError for a rotating or vibrating wall.
  void translate_wall(const std::string& name, const Vec<D>& velocity);
  // One velocity Verlet step; throws SimulationError when the integration has blown up.
  void step();
  // A force on particle `id` added to gravity's and the contacts' at every force pass from the
  // next on (an experiment's load: Python's Engine.external_forces); a zero force removes it.
  void set_external_force(ParticleId id, const Vec<D>& force);
  // Those set, by id.
  const std::vector<std::pair<ParticleId, Vec<D>>>& external_forces() const { return external_forces_; }

  // Saves or restores the state that carries a run from one step to the next.
  template <class Archive>
  void transfer(Archive& archive);

  // --- state ---
  // Its settings, but for the mesh surfaces' triangles: container() holds the walls built from them.
  const EngineSettings& settings() const { return settings_; }
  const Particles<D>& particles() const { return particles_; }
  Particles<D>& particles() { return particles_; }
  const Container<D>& container() const { return container_; }
  Container<D>& container() { return container_; }  // the experiment opens the gate
  // The container with its moving walls and gate where they started: what the wall-stress
  // elements are laid on, alike in a run and in its resumed part.
  Container<D> container_as_built() const;
  const NeighborList<D>& neighbors() const { return neighbors_; }
  double cutoff_ratio() const { return cutoff_ratio_; }
  // Over MPI ranks, this rank's slab (its tests look into it); its own particles are the first
  // owned() slots, ghosts (copies of the neighbouring slabs' particles) after them. One rank:
  // all of them.
  const Domain<D>& domain() const { return domain_; }
  std::size_t owned() const { return domain_.owned(particles_); }
  // This rank's slab holds x: this is the rank to add a particle placed there.
  bool owns(const Vec<D>& x) const { return domain_.owns(x); }
  const DomainBalance& balance() const { return domain_.balance(); }  // this rank's
  int threads() const { return threads_; }
  double time() const { return time_; }
  std::uint64_t step_count() const { return step_count_; }
  const Vec<D>& gravity() const { return gravity_; }

  // --- what the last force pass found ---
  const ContactCounters& counters() const { return counters_; }
  // Which contacts the force passes list in contact_records() (for measurements): none, the
  // wall contacts only (wall stress), or all.
  enum class Recording { none, walls, all };
  void record_contacts(Recording what) { recording_ = what; }
  const std::vector<ContactRecord<D>>& contact_records() const { return records_; }
  std::uint64_t damping_limited_total() const { return damping_limited_total_; }
  const StageTimes& stage_times() const { return stage_times_; }

  // --- the run over every MPI rank ---
  // The experiment above the engine asks these, never the ranks themselves. Each is collective
  // (every rank calls it alike); on one rank it is this rank's value.
  int rank() const { return domain_.comm().rank(); }  // rank 0 writes the files
  int ranks() const { return domain_.comm().size(); }
  bool any_rank(bool x) const { return domain_.comm().any(x); }
  std::uint64_t global_sum(std::uint64_t x) const { return domain_.comm().sum(x); }
  std::uint64_t global_count() const;  // every rank's own particles
  double global_mass() const;
  // The highest centre among the particles slower than `speed` (0 when none is above 0).
  double highest_centre(double speed) const;
  // Every rank's own particles with a centre strictly between the heights, on every rank.
  struct Sphere {
    Vec<D> position;
    double diameter;
  };
  std::vector<Sphere> spheres_between(double low, double high) const;
  // The last force pass's counters, summed (maxima: the largest) over the ranks.
  ContactCounters global_counters() const;
  std::uint64_t global_damping_limited_total() const;
  // The balance's counts summed over the ranks (the imbalance and re-cuts are every rank's).
  DomainBalance global_balance() const;
  // Every rank's records (trivially copyable), in rank order, on every rank.
  template <class T>
  std::vector<T> gathered(const std::vector<T>& mine) const {
    return all_gather_records(domain_.comm(), mine);
  }
  // Every rank's own particles, all their fields, and every rank's contact records of the last
  // force pass, in rank order on rank 0 (the others get none).
  Particles<D> gather_particles() const;
  std::vector<ContactRecord<D>> gather_contact_records() const;

  // --- observers (read-only) ---
  double translational_kinetic_energy() const;
  double rotational_kinetic_energy() const;
  double gravitational_potential_energy() const;  // relative to height 0
  double elastic_energy() const;                  // stored in the normal springs

private:
  void half_kick();
  void drift();
  void update_neighbors();
  void rebuild_neighbors(bool sort);
  void compute_forces();
  void add_external_forces();
  template <class Law, class Tangential, class Rolling, class Cohesion>
  void pair_contact(const Law& law, const Tangential& tangential, const Rolling& rolling, const Cohesion& cohesion,
                    std::size_t k, ForceSink<D>& sink, ContactCounters& counters,
                    std::vector<ContactRecord<D>>& records);
  template <class Law, class Tangential, class Rolling, class Cohesion>
  void pair_forces(const Law& law, const Tangential& tangential, const Rolling& rolling, const Cohesion& cohesion);
  void sort_particles();
  void wall_pass();
  template <class Rolling, class Cohesion>
  void wall_forces();
  void find_wall_candidates();
  void find_listed_wall_candidates();
  void check_health() const;
  void move_gate(double dt);
  void place_gate();  // where it started, moved by gate_moved_: the same bits after a resume
  void give_gate_velocity();  // to the gate's patches, from gate_velocity_
  // The gate's and the moving walls' start held, the walls with a prescribed motion
  // (settings.wall_motions) found by name and checked.
  void set_up_moving_walls();
  // Where the moving walls are at time t, and their velocities (from their start: a resume's bits).
  void place_moving_walls(double t);
  void move_walls();  // to the end of this step, counting their travel towards a rebuild
  std::vector<typename NeighborList<D>::Carried> live_histories() const;
  void restart_spread(const std::vector<typename NeighborList<D>::Carried>& histories);

  EngineSettings settings_;  // its part only: nothing of filling, outputs or measurements
  Container<D> container_;
  Domain<D> domain_;
  Particles<D> particles_;
  NeighborList<D> neighbors_;
  Vec<D> gravity_{};
  double cutoff_ratio_ = 1.0;
  double wall_bond_reach_ = 0.0;  // how far beyond its cut-off, in h, a wall contact's bond may hold
  double time_ = 0.0;
  std::uint64_t step_count_ = 0;

  // per particle, the wall patches it may touch (bit w: patch w), as of pair-list revision
  // wall_candidates_revision_ (a rebuild or a removal)
  std::vector<std::uint64_t> wall_candidates_;
  std::vector<std::uint32_t> near_wall_;  // the particles with any, in order
  // beyond 64 patches: near_wall_[q]'s candidates are candidate_patches_[candidate_start_[q] ...
  // candidate_start_[q + 1]), found through the grid
  PatchGrid<D> patch_grid_;
  std::vector<std::uint32_t> candidate_start_, candidate_patches_;
  // A sliding gate: its velocity, how far it has moved (what a checkpoint restores), the way it
  // has left to go, and how far walls have moved since the last neighbour rebuild (a rebuild
  // is due when that reaches half the skin, as for a particle; the patch grid is stale).
  Vec<D> gate_velocity_{}, gate_moved_{};
  // The patches as built (the gate shut, the moving walls at their start), with their plane
  // normals, by patch; empty without a gate or a moving wall.
  std::vector<WallShape<D>> wall_start_;
  std::vector<Vec<D>> normal_start_;
  // The prescribed motions, each one's farthest patch corner from its axis (a rotation's
  // travel), and each patch's motion (-1: none).
  std::vector<WallMotion> motions_;
  std::vector<double> motion_reach_;
  std::vector<int> patch_motion_;
  double gate_travel_left_ = 0.0, wall_travel_since_rebuild_ = 0.0;
  bool patch_grid_stale_ = false;
  std::uint64_t wall_candidates_revision_ = ~std::uint64_t{0};

  std::vector<std::pair<ParticleId, Vec<D>>> external_forces_;  // sorted by id

  ContactCounters counters_;
  Recording recording_ = Recording::none;
  std::vector<ContactRecord<D>> records_;

  // threads: each has its own counters and records, merged in thread order
  int threads_ = 1;
  std::vector<ParticleRows> particle_rows_;  // the vector pair pass's copy of the particles
  // The distinct wall materials (one for the analytic containers; a mesh's surfaces may each
  // have their own) and each patch's: a batch of wall contacts is of one material.
  std::vector<MaterialPair> wall_materials_;
  std::vector<std::uint8_t> patch_material_;
  // thread t's particle–wall contacts of material m, for the vector kernel: [t * materials + m]
  std::vector<ContactBatch<D>> wall_batches_;
  // With several threads: the first share of the contact list to touch each slot (the thread
  // count is the engine's for life), and each share's terms on the slots of earlier shares
  // (ForceSink).
  FirstShares first_share_;
  std::vector<std::vector<typename ForceSink<D>::Deferred>> deferred_;
  std::vector<ContactCounters> thread_counters_;
  std::vector<std::vector<ContactRecord<D>>> thread_records_;
  std::uint64_t damping_limited_total_ = 0;
  StageTimes stage_times_;
};

}  // namespace hopperdem
