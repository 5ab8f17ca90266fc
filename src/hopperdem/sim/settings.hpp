#pragma once
#include <cmath>
#include <numbers>
// Everything a run needs, as plain data, in four parts by who reads them. Filled and validated
// from a scenario file by session/scenario (whose registry holds each setting's key path, unit,
// meaning, default and field); tests and benchmarks may fill it directly.
#include <cstdint>
#include <string>
#include <vector>

#include "hopperdem/contact/contact_force.hpp"
#include "hopperdem/contact/normal_laws.hpp"
#include "hopperdem/geometry/container.hpp"
#include "hopperdem/geometry/mesh.hpp"
#include "hopperdem/geometry/wall_motion.hpp"
#include "hopperdem/particles/sizes.hpp"

namespace hopperdem {

// `none`: the caller adds every particle itself (tests, benchmarks, embedding programs).
enum class FillMethod { gradual, lattice, file, none };
// Where the gradual-filling slab sits: following the free surface (SPEC convention) or fixed
// at the top of the hopper.
enum class SlabPlacement { surface, top };

struct FillSettings {
  FillMethod method = FillMethod::gradual;
  SlabPlacement slab = SlabPlacement::surface;
  double rate = 200.0;        // particles per unit time
  double interval = 0.25;      // time between insertion bursts
  double gap = 1.0;           // slab bottom above the bed top
  double thickness = 4.0;     // slab thickness
  double random_speed = 0.3;  // each velocity component uniform in [−s, s]
  double initial_speed = 4.0; // downward speed at insertion, added to the random part
  int max_tries = 50;         // placement attempts per particle and burst
  double bed_speed = 0.5;     // a particle slower than this counts as part of the bed
  bool feed = false;          // go on inserting after t_open, up to `count` inside
  double feed_width = 0.0;    // the slab's width about the axis (a central feed pours a heap); 0: all of it
  double lattice_spacing = 1.1;
  double lattice_bottom = 10.0;  // height of the lowest lattice layer
  std::string file;              // initial particles (FillMethod::file)
};

// Coarse-grained fields (measure/coarse_grain.hpp) over the static and dynamic windows.
enum class FieldGrid { automatic, axisymmetric, plane, slice };
struct FieldSettings {
  bool enabled = true;
  double width = 0.5;     // the Gaussian's standard deviation, σ
  double cutoff = 3.0;    // its support, in widths
  double spacing = 0.5;   // pixel size, σ
  double interval = 0.25; // time between the snapshots averaged
  FieldGrid grid = FieldGrid::automatic;
  double stagnant_fraction = 0.05;      // stagnant: mean speed below this fraction of the outlet's
  double internal_friction_angle = 0;   // δ for Jenike's boundary, degrees; 0: measured from the fields
};

// Clogging (issue 13): the flow has arrested when nothing has left for `quiet_time`, the bed is
// at rest and particles over the opening span it; the arch's region (within `arch_margin` of the
// opening's edge, below B + `arch_margin`) is then moved to the top of the bed and the flow
// goes on.
struct ClogSettings {
  bool enabled = false;
  double quiet_time = 1.0;        // no particle discharged for this long
  double kinetic_energy = 0.01;   // mean kinetic energy per particle below this, mgσ
  double arch_margin = 1.0;       // the arch's region: this beyond the opening's edge and above B, σ
  int clogs = 0;                  // end the run after this many clogs; 0: at t_stop
};

// An inclined chute (issue 29; Silbert et al., PRE 64, 051302, 2001): a box periodic along x,
// tilted by `angle` (gravity turned down the slope, towards +x), on a floor made rough by fixed
// particles, and its flow's profiles through the depth averaged over [t_open, t_stop].
enum class ChuteBase { flat, rough };
struct ChuteSettings {
  double angle = 0.0;  // degrees; 0: no chute
  ChuteBase base = ChuteBase::flat;
  double base_diameter = 1.0;
  double base_roughness = 0.5;    // the base particles' heights: uniform in [0, this] diameters above the floor
  double profile_bin = 0.5;       // the profiles' bins through the depth, σ
  double profile_interval = 0.05; // time between the profiles averaged (the base force is noisy: many)

  bool enabled() const { return angle > 0.0; }
};

// The settings by who reads them. The engine holds only its part (EngineSettings); the
// experiment, the outputs and the measurements read theirs from the whole Settings. Each plain
// setting's scenario default and key are in the registry (session/settings.cpp); the
// initialisers here are the defaults of code that fills Settings by hand (tests, benchmarks).

// The pair pass's arithmetic (issue 30): double throughout (the reference, the same bits on any
// thread count and from any resume), or the contact in float lanes from a separation found in
// double ("mixed": faster, judged by its statistics against double runs' seed-to-seed scatter).
enum class Precision { full_double, mixed };

// The engine's: the particles' world, the contact, the walls, the integration, the neighbours.
struct EngineSettings {
  int dimension = 3;
  int threads = 1;  // OpenMP threads; 0: every core
  bool vector_pass = true;  // particle–particle forces a vector of contacts at a time (same bits as one at a time)
  Precision precision = Precision::full_double;
  std::vector<double> gravity;  // resolved to dimension components
  double max_speed = 100.0;  // a particle faster than this stops the run

  // container
  ContainerKind container = ContainerKind::hopper;
  HopperShape hopper;
  BoxShape box;
  MeshShape mesh_shape;                    // container mesh: the built-in surfaces, if any
  std::vector<MeshSurface> mesh_surfaces;  // container mesh (3D): the built-in's, then the files'
  double feature_angle = 15.0;             // degrees: a mesh's edges folded less are smooth
  PeriodicAxes periodic;                   // a box's or mesh's horizontal axes that wrap
  // Walls with a prescribed motion (a box's walls, a mesh's surfaces), by the name of their patches.
  std::vector<NamedMotion> wall_motions;

  // contact
  NormalLaw law = ContinuousLaw{};
  TangentialModel tangential = MindlinTangential{};
  RollingModel rolling = NoRolling{};
  CohesionModel cohesion = NoCohesion{};
  MaterialPair particle_pair;
  MaterialPair wall_pair{0.3, 0.37, 0.5, 0.5};
  // Container mesh: each surface's wall material, by surface index (empty: all wall_pair).
  std::vector<MaterialPair> surface_pairs;
  ContactConventions conventions;

  double step = 0.001;  // Δt

  // neighbour search
  double skin = 0.3;
  int sort_interval = 20;  // re-order particles along the cell grid every this many list rebuilds
  // over MPI ranks: the slabs are re-cut at a rebuild once the largest work of a rank (its
  // particles and their contact-list entries) exceeds the mean by this factor
  double rebalance_threshold = 1.1;
  // The neighbour grid's vertical reach besides the walls', which the experiment knows
  // (engine_settings in sim/simulation.hpp): the lowest a particle goes (below the outlet, to
  // its removal depth) and the highest one starts (a lattice release's top; 0: the walls').
  double grid_bottom = -5.0;
  double grid_top = 0.0;
  // The time-step check's limit (sim/time_step.hpp), for the health check's message.
  double step_limit = 0.0;
};

// The experiment's (Simulation<D>): filling, the gate, the outlet, clogging, the times.
struct ExperimentSettings {
  std::uint64_t seed = 1;
  int count = 8000;
  SizeDistribution sizes;  // diameters: SPEC's uniform δ (0.1), a discrete mixture, or a lognormal
  // A mesh's gate slides out at t_open at this speed along this unit direction (0: it is
  // removed at once, as the analytic hoppers' gate).
  double gate_speed = 0.0;
  std::vector<double> gate_direction{1.0, 0.0, 0.0};
  double open = 50.0;
  double stop = 75.0;
  double stability_factor = 0.3;  // Δt ≤ factor·√(m_eff/k_max)
  double design_load = 250.0;     // largest static contact load the step check allows for, mg
  FillSettings fill;
  double removal_depth = 3.0;  // below the outlet, a particle leaves the run
  bool stop_on_arch = true;    // end an ordinary run once its flow has arrested over an arch (issue 28)
  ClogSettings clogging;
  ChuteSettings chute;
};

// The outputs' (session/run.*).
// The physical scales of a scenario written in SI (issue 41; units.*): sigma's length, the
// particles' density and g. The engine runs in reduced units (SPEC §1: sigma, m = the mass of a
// sphere of diameter sigma, g); these turn its outputs back into SI. diameter 0: none given.
struct PhysicalUnits {
  double diameter = 0;   // m
  double density = 0;    // kg/m^3
  double gravity = 9.81; // m/s^2
  bool given() const { return diameter > 0; }
  double mass() const { return density * std::numbers::pi / 6.0 * diameter * diameter * diameter; }  // kg
  double time() const { return std::sqrt(diameter / gravity); }   // s
  double force() const { return mass() * gravity; }                // N
  double stress() const { return force() / (diameter * diameter); }  // Pa
  double mass_rate() const { return mass() / time(); }             // kg/s
};

struct OutputSettings {
  PhysicalUnits units;
  double timeseries_interval = 0.1;
  std::vector<double> snapshot_times;
  double snapshot_interval = 0.0;  // 0: only the listed times
  bool snapshot_csv = false;
  double rate_skip = 2.0;          // discharge-rate window starts this long after t_open
  double rate_end_fraction = 0.85; // ... and ends when this fraction of the mass has left
  double progress_interval = 0.5;  // wall seconds between progress lines
  bool contact_csv = true;         // contact list beside each CSV snapshot
};

// The measurements' and the theory's (measure/, SPEC §6, PHYSICS §1).
struct MeasureSettings {
  double wall_element = 2.0;                 // wall element length along the wall
  std::vector<double> static_window{-2, 0};  // relative to t_open
  std::vector<double> dynamic_window{1, 3};  // relative to t_open
  double slice_thickness = 2.0;
  double region_lateral = 4.0, region_bottom = 2.0, region_top = 9.0;  // packing / histogram region
  // A rotating drum's angle of repose (measure/drum.hpp): sampled every `drum_interval` turns
  // from `drum_settle` turns after the ramp's end.
  double drum_settle = 0.25, drum_interval = 0.01;
  FieldSettings fields;
  double beverloo_coefficient = 0.58;
  double beverloo_k = 1.4;
  double rose_tanaka_beta = 45.0;  // degrees
};

// A whole run's.
struct Settings : EngineSettings, ExperimentSettings, OutputSettings, MeasureSettings {};

}  // namespace hopperdem
