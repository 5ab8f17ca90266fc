// The engine and the experiment spread over MPI ranks (run under mpirun with 2, 3 and 4 ranks;
// on one rank it checks the serial path): particles conserved through migration, insertion and
// removal; results that agree with a one-rank run of the same scenario to rounding.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <numbers>
#include <set>

#include "hopperdem/parallel/communicator.hpp"
#include "hopperdem/sim/simulation.hpp"
#include "scenes.hpp"

namespace hopperdem {
namespace {

const Communicator& world() { return Communicator::world(); }

template <int D>
struct Placed {
  ParticleId id;
  Vec<D> position, velocity;
};

// Every rank's own particles (not the ghosts), on every rank, by id.
template <int D>
std::map<ParticleId, Placed<D>> everyone(const Simulation<D>& sim) {
  std::vector<Placed<D>> mine;
  const Particles<D>& p = sim.particles();
  for (std::size_t i = 0; i < sim.engine().owned(); ++i) mine.push_back({p.id[i], p.position[i], p.velocity[i]});
  std::map<ParticleId, Placed<D>> all;
  for (const Placed<D>& q : all_gather_records(world(), mine)) {
    EXPECT_TRUE(all.emplace(q.id, q).second) << "particle " << q.id << " owned by two ranks";
  }
  return all;
}

// The largest distance between a particle here and the same particle (by id) in the serial run.
template <int D>
double largest_difference(const std::map<ParticleId, Placed<D>>& all, const Simulation<D>& serial) {
  const Particles<D>& p = serial.particles();
  const std::size_t owned = serial.engine().owned();  // a periodic container's images follow
  EXPECT_EQ(all.size(), owned);
  double largest = 0;
  for (std::size_t i = 0; i < owned; ++i) {
    const auto it = all.find(p.id[i]);
    if (it == all.end()) return INFINITY;
    largest = std::max(largest, norm(serial.engine().container().periodic.nearest(it->second.position - p.position[i])));
  }
  return largest;
}

// Filling, settling and the discharge of the small hopper on every rank count: each particle
// owned by exactly one rank, every inserted particle either inside or counted out, the same
// mass out as the serial run's within the chaos of a few hundred particles.
template <int D>
void check_conservation() {
  Settings s = scenes::small_hopper(D);
  s.rebalance_threshold = 1.05;  // re-cut often: migration across moving boundaries
  Simulation<D> sim(s);
  std::uint64_t recuts_seen = 0;
  while (sim.phase() != Phase::done) {
    sim.run_until(sim.time() + 1.0);
    const auto all = everyone(sim);  // and no particle on two ranks
    // Every particle inserted is inside or has been counted out (and maybe removed since).
    EXPECT_EQ(sim.inserted(), sim.particles_inside() + sim.discharge_events().size()) << "t = " << sim.time();
    EXPECT_LE(sim.particles_inside(), all.size());
    recuts_seen = sim.engine().domain().balance().recuts;
  }
  EXPECT_EQ(sim.inserted(), static_cast<std::uint64_t>(s.count));
  EXPECT_GT(sim.discharge_events().size(), static_cast<std::size_t>(s.count / 2));
  std::set<ParticleId> out;
  for (const auto& e : sim.discharge_events()) EXPECT_TRUE(out.insert(e.id).second) << "particle " << e.id << " counted out twice";
  if (world().parallel()) {
    EXPECT_GT(recuts_seen, 0u) << "the slabs were never re-cut: nothing migrated";
  }
}
TEST(Ranks, ParticlesConservedThroughFillSettleAndDischarge2D) { check_conservation<2>(); }
TEST(Ranks, ParticlesConservedThroughFillSettleAndDischarge3D) { check_conservation<3>(); }

// Four time units of filling and settling, with the slabs re-cut as the bed grows: the same
// particles at the same places as one rank, to rounding (the forces on a particle are summed
// in another order), as across thread counts.
template <int D>
void check_agreement(Settings s = scenes::small_hopper(D), double tolerance = 1e-9) {
  s.open = 3.0;
  s.stop = 4.0;
  Simulation<D> spread(s), serial(s, Communicator::single());
  // The last step lists every contact: their tangential histories must agree too.
  for (Simulation<D>* sim : {&spread, &serial}) {
    sim->run_until(s.stop - s.step);
    sim->record_contacts(Simulation<D>::Recording::all);
    sim->step();
  }
  const auto all = everyone(spread);
  ASSERT_GT(all.size(), 50u);
  if (world().parallel()) {  // the particles really are spread, with ghosts between the slabs
    const auto owned = static_cast<std::uint64_t>(spread.engine().owned());
    EXPECT_LT(world().max(owned), all.size());
    EXPECT_GT(world().sum(static_cast<std::uint64_t>(spread.particles().size()) - owned), 0u);
  }
  if (world().parallel()) {
    EXPECT_GT(world().sum(spread.engine().domain().balance().migrated), 0u) << "no particle changed rank";
  }
  // Friction through the migrations: the same contacts with the same δ_t (none reset).
  const OutputState<D> gathered = spread.output_state(false, true);
  if (world().rank() == 0) {
    std::map<std::pair<ParticleId, std::uint64_t>, Vec<D>> serial_history;
    for (const auto& r : serial.contact_records())
      if (!r.wall) serial_history[{r.a, r.b}] = r.displacement;
    std::size_t pairs = 0, loaded = 0;
    double worst = 0;
    for (const auto& r : gathered.contact_records()) {
      if (r.wall) continue;
      ++pairs;
      const auto it = serial_history.find({r.a, r.b});
      ASSERT_NE(it, serial_history.end()) << "a contact one rank does not have: " << r.a << "-" << r.b;
      worst = std::max(worst, norm(r.displacement - it->second));
      loaded += norm(r.displacement) > 1e-3 ? 1 : 0;
    }
    EXPECT_EQ(pairs, serial_history.size());
    EXPECT_GT(loaded, pairs / 4);  // most contacts carry a history worth comparing
    EXPECT_LT(worst, tolerance);
  }
  const double difference = largest_difference(all, serial);
  EXPECT_LT(difference, tolerance);  // measured: 1e-13 after 4 time units on 2 and 3 ranks
  ::testing::Test::RecordProperty("largest_difference", fmt::format("{:.3g}", difference));
  EXPECT_EQ(spread.inserted(), serial.inserted());
  EXPECT_EQ(world().sum(spread.counters().contacts), serial.counters().contacts);
  EXPECT_NEAR(spread.translational_kinetic_energy(), serial.translational_kinetic_energy(),
              1e-6 * serial.translational_kinetic_energy());
}
TEST(Ranks, ShortRunAgreesWithOneRank2D) { check_agreement<2>(); }
TEST(Ranks, ShortRunAgreesWithOneRank3D) { check_agreement<3>(); }
// The rolling spring's torque travels with its pair as δ_t does (a lost one would turn the
// particles apart far beyond rounding within the four time units).
template <int D>
Settings with_rolling_spring() {
  Settings s = scenes::small_hopper(D);
  s.rolling = EpsdRolling{};
  s.particle_pair.rolling_friction = 0.3;
  s.wall_pair.rolling_friction = 0.2;
  return s;
}
TEST(Ranks, ShortRunWithTheRollingSpringAgreesWithOneRank2D) { check_agreement<2>(with_rolling_spring<2>()); }
TEST(Ranks, ShortRunWithTheRollingSpringAgreesWithOneRank3D) { check_agreement<3>(with_rolling_spring<3>()); }
// Liquid bridges likewise: a bond held across a gap, of a pair straddling two ranks too.
template <int D>
Settings with_liquid_bridges() {
  Settings s = scenes::small_hopper(D);
  s.cohesion = LiquidBridge{};
  s.particle_pair.bridge_volume = s.wall_pair.bridge_volume = 2e-3;
  s.particle_pair.surface_tension = 0.3;
  s.wall_pair.surface_tension = 0.2;
  return s;
}
TEST(Ranks, ShortRunWithLiquidBridgesAgreesWithOneRank2D) { check_agreement<2>(with_liquid_bridges<2>()); }
TEST(Ranks, ShortRunWithLiquidBridgesAgreesWithOneRank3D) { check_agreement<3>(with_liquid_bridges<3>()); }
// In mixed precision a pair straddling two ranks has the same float contact on both (it is
// found from the same double positions); the sums' order differs as in double, and where the
// last bit of such a difference flips a float rounding the force moves by 6e-8 of itself (the
// tolerance's margin; measured 4e-15 on 2 ranks and 2e-15 on 3).
template <int D>
Settings in_mixed_precision() {
  Settings s = scenes::small_hopper(D);
  s.precision = Precision::mixed;
  return s;
}
TEST(Ranks, ShortRunInMixedPrecisionAgreesWithOneRank3D) { check_agreement<3>(in_mixed_precision<3>(), 1e-6); }
// The same in a mesh container (the pyramid: its triangles, like the analytic patches, on
// every rank; each particle's contacts with them its owner's).
TEST(Ranks, ShortRunInAMeshPyramidAgreesWithOneRank) {
  Settings s = scenes::small_hopper(3);
  s.container = ContainerKind::mesh;
  s.hopper.half_angle = 30.0;
  s.mesh_shape.kind = BuiltinShape::pyramid;
  s.mesh_surfaces = builtin_mesh(s.hopper, s.mesh_shape);
  check_agreement<3>(s);
}

// A slot of periodic depth (the wedge, its flat ends taken away): each rank's slab wraps along y,
// its own images beside the other ranks' ghosts, and pairs across the seam and a rank boundary
// at once computed on both ranks; the histories of image pairs migrate by their ids.
TEST(Ranks, ShortRunInAPeriodicSlotAgreesWithOneRank) {
  Settings s = scenes::small_hopper(3);
  s.container = ContainerKind::mesh;
  s.hopper = {8.0, 4.0, 30.0, 20.0};
  s.mesh_shape.kind = BuiltinShape::wedge;
  s.mesh_shape.depth = 5.0;
  s.mesh_surfaces = builtin_mesh(s.hopper, s.mesh_shape);
  s.periodic.y = true;
  check_agreement<3>(s);
}

// An inclined chute on a rough base: the fixed particles spread over the ranks with the
// flowing ones (they travel as ghosts and images, fixed), the flow filling and running down
// the 20° slope across the seams.
TEST(Ranks, ShortRunDownAChuteAgreesWithOneRank) {
  Settings s = scenes::small_hopper(3);
  s.container = ContainerKind::box;
  s.box = {8.0, 6.0, 20.0};
  s.periodic = {true, true};
  s.chute.angle = 20.0;
  s.chute.base = ChuteBase::rough;
  const double theta = 20.0 * std::numbers::pi / 180.0;
  s.gravity = {std::sin(theta), 0.0, -std::cos(theta)};
  check_agreement<3>(s);
}

// Clogging over ranks: the hand-placed arch over a 1.6σ outlet (test_clogging.cpp) found from
// the particles of every rank, its particles moved to the top of the bed, the arch formed and
// found again: the same clogs as one rank, the particles at the same places to rounding.
TEST(Ranks, ClogsAreFoundAndBrokenAsOnOneRank) {
  // 21 000 steps of a few dozen discs: their collectives dominate, and on 3 or 4 ranks
  // oversubscribing this machine's 2 cores each waits for a time slice (200 s on 3 ranks).
  if (world().size() > 2) GTEST_SKIP() << "run on 1 and 2 ranks";
  const Settings s = scenes::arch_hopper();
  Simulation<2> spread(s), serial(s, Communicator::single());
  for (Simulation<2>* sim : {&spread, &serial}) {
    scenes::open_with_witness(*sim);
    scenes::place_arch(*sim);
    for (int row = 0; row < 4; ++row)  // a bed over it, on every rank's slab as the slabs are cut
      for (int column = 0; column < 8; ++column)
        sim->add_particle({{-3.85 + 1.1 * column, 2.6 + 1.1 * row}}, {}, 0.0, 1.0);
    sim->run_until(21.0);  // four clogs
  }
  ASSERT_GE(serial.clogs().size(), 2u) << "the arch should form again after it is broken";
  ASSERT_EQ(spread.clogs().size(), serial.clogs().size());
  for (std::size_t k = 0; k < serial.clogs().size(); ++k) {
    EXPECT_EQ(spread.clogs()[k].detected, serial.clogs()[k].detected) << "clog " << k;
    EXPECT_EQ(spread.clogs()[k].avalanche, serial.clogs()[k].avalanche) << "clog " << k;
    EXPECT_EQ(spread.clogs()[k].moved, serial.clogs()[k].moved) << "clog " << k;
  }
  const auto all = everyone(spread);
  if (world().parallel()) {  // the bed really is spread over the ranks
    EXPECT_LT(world().max(static_cast<std::uint64_t>(spread.engine().owned())), all.size());
  }
  EXPECT_LT(largest_difference(all, serial), 1e-9);
}

// The slabs are cut by work, not by particle count: a dense bed (every sphere touching its
// lattice neighbours: 1 + 6 · 0.25 units) below sparse spheres that touch nothing (1 unit).
// All drift sideways together, so that the lists are rebuilt and the slabs re-cut from the
// contact lists; then each rank's work is within a bed layer of the mean while its particle
// counts are not even.
TEST(Ranks, SlabsAreCutByWorkNotByCount) {
  Settings s = scenes::quiet_box(3);
  Simulation<3> sim(s);
  const Vec3 drift{{1.0, 0.0, 0.0}};
  for (int x = -5; x < 5; ++x)
    for (int y = -5; y < 5; ++y)
      for (int z = 0; z < 24; ++z) sim.add_particle(Vec3{{x + 0.5, y + 0.5, z + 0.5}}, drift, {}, 1.0);
  for (int x = -6; x < 6; ++x)
    for (int y = -6; y < 6; ++y)
      for (int z = 0; z < 6; ++z) sim.add_particle(Vec3{{2.0 * x, 2.0 * y, 27.0 + 2.0 * z}}, drift, {}, 1.0);
  while (sim.neighbors().rebuilds() < 5) sim.step();
  if (!world().parallel()) return;
  const double owned = static_cast<double>(sim.engine().owned());
  const double count_imbalance = world().max(owned) / (world().sum(owned) / world().size());
  EXPECT_GE(sim.engine().domain().balance().recuts, 2u) << "never re-cut from the contact lists";
  EXPECT_LT(sim.engine().domain().balance().imbalance, 1.15);
  EXPECT_GT(count_imbalance, 1.15) << "the particle counts are even: the cut ignored the work";
}

// A loaded, sliding contact carried across a rank boundary. Gravity tilted towards a side wall
// presses sphere A against the wall and sphere B against A; both slide down past the boundary
// between the two lowest slabs (fixed: no re-cut), A held back by its wall friction, so B slides
// along A under load the whole way. The pair's friction force, step by step, is the one-rank
// run's to rounding: no reset of δ_t when the particles change rank (nor of A's wall history).
TEST(Ranks, LoadedContactSlidesAcrossABoundaryWithoutAJump) {
  Settings s = scenes::quiet_box(3);
  s.gravity = {-1.0, 0.0, -1.0};
  // μ_w a little above μ: A's wall friction holds it back by slightly more than B's friction
  // on A, so B creeps down along A (0.1 g relative); damped, the pair stays closed.
  s.particle_pair = {0.3, 0.73, 0.5, 0.5};
  s.wall_pair = {0.35, 0.73, 0.5, 0.5};
  s.rebalance_threshold = 1e9;
  Simulation<3> spread(s), serial(s, Communicator::single());
  // Just above the lowest boundary between slabs (one rank: at the same height).
  const std::vector<double>& cuts = spread.engine().domain().cuts();
  const double boundary = cuts.empty() ? 20.0 : cuts.front();
  // Placed pressed together, at about their loads' overlaps (the mirror wall's 2h: 0.002 for
  // A's 2 mg, the pair 0.002 for B's 1 mg), so that nothing bounces; B 0.2 higher than A.
  const Vec3 a{{-19.502, 0.0, boundary + 0.3}};
  const double rise = 0.2, apart = 0.998;
  const Vec3 b = a + Vec3{{std::sqrt(apart * apart - rise * rise), 0.0, rise}};
  for (Simulation<3>* sim : {&spread, &serial}) {
    sim->add_particle(a, {}, {}, 1.0);  // A, against the wall at x = -20
    sim->add_particle(b, {}, {}, 1.0);  // B, on A's side
    sim->record_contacts(Simulation<3>::Recording::all);
  }
  auto pair = [](const std::vector<ContactRecord<3>>& records) {
    for (const auto& r : records)
      if (!r.wall) return r;
    return ContactRecord<3>{};
  };
  double worst = 0, least_load = INFINITY, largest_friction = 0;
  bool crossed = false;
  for (int step = 0; step < 1500; ++step) {  // both cross near step 1000
    spread.step();
    serial.step();
    const OutputState<3> state = spread.output_state(false, true);
    if (world().rank() != 0) continue;
    const ContactRecord<3> mine = pair(state.contact_records()), reference = pair(serial.contact_records());
    worst = std::max(worst, norm(mine.tangential - reference.tangential));
    if (step > 0) least_load = std::min(least_load, reference.elastic_normal);
    largest_friction = std::max(largest_friction, norm(reference.tangential));
    for (const Vec3& x : serial.particles().position) crossed |= x[2] < boundary - 0.2;
  }
  if (world().parallel()) {
    EXPECT_GE(world().sum(spread.engine().domain().balance().migrated), 2u) << "they did not change rank";
  }
  if (world().rank() == 0) {
    EXPECT_TRUE(crossed) << "the spheres never went below the boundary";
    EXPECT_GT(least_load, 0.1) << "the contact opened";  // its load: about B's weight, 1
    EXPECT_GT(largest_friction, 0.1) << "no friction to carry";
    EXPECT_LT(worst, 1e-9);
  }
}

}  // namespace
}  // namespace hopperdem

int main(int argc, char** argv) {
  hopperdem::MpiSession mpi(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  if (hopperdem::Communicator::world().rank() != 0) {  // one report, rank 0's
    auto& listeners = ::testing::UnitTest::GetInstance()->listeners();
    delete listeners.Release(listeners.default_result_printer());
  }
  const int failed = RUN_ALL_TESTS();
  return hopperdem::Communicator::world().any(failed != 0) ? 1 : 0;
}
