// Neighbour lists against brute force, results independent of the skin, the hopper's
// geometry, shared wall edges, and mass conservation through a whole experiment.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "hopperdem/errors.hpp"

#include "hopperdem/sim/simulation.hpp"
#include "scenes.hpp"

namespace hopperdem {
namespace {

template <int D>
Particles<D> random_particles(std::size_t n, double extent, std::uint64_t seed) {
  Particles<D> p;
  std::mt19937_64 random(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (std::size_t i = 0; i < n; ++i) {
    Vec<D> x;
    for (int k = 0; k < D; ++k) x[k] = extent * unit(random);
    // ids deliberately not in slot order
    p.add(1000 - i * 7 % 997, x, Vec<D>{}, Spin<D>{}, 0.9 + 0.1 * unit(random));
  }
  return p;
}

template <int D>
void check_against_brute_force() {
  const double ratio = 1.2, skin = 0.3, extent = 8.0;
  const Particles<D> p = random_particles<D>(D == 2 ? 60 : 400, extent, 11);
  NeighborList<D> list;
  Vec<D> lower{}, upper{};
  for (int k = 0; k < D; ++k) upper[k] = extent;
  list.configure(lower, upper, ratio, skin);
  list.update(p, ratio);
  std::set<PairKey> listed(list.keys().begin(), list.keys().end());
  EXPECT_EQ(listed.size(), list.pairs().size()) << "no pair twice";
  std::size_t expected = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      const double reach = ratio * 0.5 * (p.diameter[i] + p.diameter[j]) + skin;
      const PairKey key{std::min(p.id[i], p.id[j]), std::max(p.id[i], p.id[j])};
      const bool near = norm2(p.position[i] - p.position[j]) < reach * reach;
      EXPECT_EQ(near, listed.count(key) == 1) << i << " " << j;
      expected += near;
    }
  EXPECT_EQ(expected, list.pairs().size());
  EXPECT_GT(expected, 10u);
  for (const auto& pair : list.pairs()) EXPECT_LT(p.id[pair.i], p.id[pair.j]);  // oriented by id
}

TEST(NeighborList, MatchesBruteForce2D) { check_against_brute_force<2>(); }
TEST(NeighborList, MatchesBruteForce3D) { check_against_brute_force<3>(); }

TEST(NeighborList, HistorySurvivesRebuildAndReordering) {
  Particles<3> p = random_particles<3>(200, 6.0, 5);
  NeighborList<3> list;
  list.configure(Vec3{}, Vec3{{6, 6, 6}}, 1.2, 0.3);
  list.update(p, 1.2);
  // The first entry of the contact list inside its cut-off (a history beyond it is deleted).
  std::size_t c = 0;
  auto inside = [&](std::size_t e) {
    const auto [i, j] = list.contact_pairs()[e];
    return norm(p.position[j] - p.position[i]) < 1.2 * 0.5 * (p.diameter[i] + p.diameter[j]);
  };
  while (c < list.contact_pairs().size() && !inside(c)) ++c;
  ASSERT_LT(c, list.contact_pairs().size());
  const PairKey key = list.contact_key(c);
  list.contact_history()[c] = Vec3{{0.01, 0.02, 0.03}};
  // Remove some particles (slots shift), then rebuild.
  std::vector<char> remove(p.size(), 0);
  for (std::size_t i = 0; i < p.size(); i += 3)
    if (p.id[i] != key.lo && p.id[i] != key.hi) remove[i] = 1;
  p.remove_flagged(remove);
  list.invalidate();
  list.update(p, 1.2);
  EXPECT_EQ(list.history_of(key.lo, key.hi), (Vec3{{0.01, 0.02, 0.03}}));
  EXPECT_EQ(list.history_of(key.hi, key.lo), (Vec3{{-0.01, -0.02, -0.03}}));
}

// Removal renumbers the list in place: afterwards it is exactly the fresh list's pairs (by
// id, slots pointing at the right particles), histories kept, with no rebuild.
TEST(NeighborList, RemovalRenumbersWithoutRebuilding) {
  Particles<3> p = random_particles<3>(300, 6.0, 7);
  NeighborList<3> list;
  list.configure(Vec3{}, Vec3{{6, 6, 6}}, 1.2, 0.3);
  list.update(p, 1.2);
  ASSERT_LT(list.contact_pairs().size(), list.pairs().size()) << "the contact list is the near part of the pair list";
  std::map<PairKey, Vec3> before;
  for (std::size_t c = 0; c < list.contact_pairs().size(); ++c) {
    list.contact_history()[c] = Vec3{{1e-3 * (c + 1), 0, 0}};
    before[list.contact_key(c)] = list.contact_history()[c];
  }
  std::vector<char> remove(p.size(), 0);
  std::set<ParticleId> removed;
  for (std::size_t i = 1; i < p.size(); i += 4) {
    remove[i] = 1;
    removed.insert(p.id[i]);
  }
  list.remove_particles(remove);
  p.remove_flagged(remove);
  EXPECT_FALSE(list.needs_rebuild(p)) << "removal alone needs no rebuild";
  NeighborList<3> fresh;
  fresh.configure(Vec3{}, Vec3{{6, 6, 6}}, 1.2, 0.3);
  fresh.update(p, 1.2);
  std::set<PairKey> expected(fresh.keys().begin(), fresh.keys().end());
  ASSERT_EQ(list.pairs().size(), expected.size());
  for (std::size_t k = 0; k < list.pairs().size(); ++k) {
    const PairKey key = list.keys()[k];
    EXPECT_EQ(expected.count(key), 1u);
    EXPECT_FALSE(removed.count(key.lo) || removed.count(key.hi));
    EXPECT_EQ(p.id[list.pairs()[k].i], key.lo);
    EXPECT_EQ(p.id[list.pairs()[k].j], key.hi);
  }
  // The contact list too: the fresh one's entries, slots renumbered, histories kept.
  ASSERT_EQ(list.contact_pairs().size(), fresh.contact_pairs().size());
  for (std::size_t c = 0; c < list.contact_pairs().size(); ++c) {
    const PairKey key = list.contact_key(c);
    EXPECT_EQ(key, fresh.contact_key(c));
    EXPECT_EQ(p.id[list.contact_pairs()[c].i], key.lo);
    EXPECT_EQ(p.id[list.contact_pairs()[c].j], key.hi);
    EXPECT_EQ(list.contact_history()[c], before.at(key));
  }
}

// The largest distance between the same particle (by id) in two runs; the particle sets must
// match. Slots may differ: particles are re-ordered along the cell grid now and then.
template <int D>
double largest_difference(const Particles<D>& a, const Particles<D>& b) {
  EXPECT_EQ(a.size(), b.size());
  std::map<ParticleId, Vec<D>> where;
  for (std::size_t i = 0; i < b.size(); ++i) where[b.id[i]] = b.position[i];
  double largest = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    auto it = where.find(a.id[i]);
    if (it == where.end()) return INFINITY;
    largest = std::max(largest, norm(a.position[i] - it->second));
  }
  return largest;
}

// A short, dense, frictional, damped settling run gives the same trajectories with any
// skin: the skin only decides how often the list is rebuilt (differences: summation order).
// Four time units of filling and settling in the small hopper, with one setting changed.
template <int D, class Change>
Simulation<D> short_settling_run(Change change, double stop = 4.0) {
  Settings s = scenes::small_hopper(D);
  s.open = 3.0;
  s.stop = stop;
  change(s);
  Simulation<D> sim(s);
  sim.run_until(stop);
  return sim;
}

// The same, on into the discharge: the skin also bounds which particles the outlet
// bookkeeping looks at, so the same particles must cross the outlet and be removed, at the
// same steps.
template <int D>
void check_skin_independence() {
  auto run = [](double skin) { return short_settling_run<D>([&](Settings& s) { s.skin = skin; }, 7.0); };
  const Simulation<D> thin = run(0.1), thick = run(1.0);
  ASSERT_EQ(thin.particles().size(), thick.particles().size());
  ASSERT_GT(thin.particles().size(), 50u);
  EXPECT_LT(thin.particles().size(), thin.inserted());  // some were removed below the outlet
  EXPECT_GT(thin.neighbors().rebuilds(), thick.neighbors().rebuilds());
  EXPECT_LT(largest_difference(thin.particles(), thick.particles()), 1e-6);
  ASSERT_EQ(thin.discharge_events().size(), thick.discharge_events().size());
  ASSERT_GT(thin.discharge_events().size(), 10u);
  for (std::size_t e = 0; e < thin.discharge_events().size(); ++e) {
    EXPECT_EQ(thin.discharge_events()[e].id, thick.discharge_events()[e].id);
    EXPECT_EQ(thin.discharge_events()[e].time, thick.discharge_events()[e].time);
  }
}
TEST(NeighborList, ResultsIndependentOfSkin2D) { check_skin_independence<2>(); }
TEST(NeighborList, ResultsIndependentOfSkin3D) { check_skin_independence<3>(); }

// ------------------------------------------------------------------ hopper geometry
TEST(HopperGeometry, FlatBottom3DOrificeIsBWide) {
  const Container<3> c = build_hopper<3>({14.0, 9.0, 90.0, 50.0});
  ASSERT_GE(c.gate(), 0);
  // Directly above a point just inside the rim the nearest floor point is on the gate; just
  // outside it, on the base; both at height 0.
  const Vec3 inside{{4.4, 0, 0.4}}, outside{{4.6, 0, 0.4}};
  const auto& gate = c.patches[c.gate()];
  EXPECT_NEAR(norm(gate.nearest(inside) - Vec3{{4.4, 0, 0}}), 0.0, 1e-12);
  EXPECT_NEAR(norm(gate.nearest(outside) - Vec3{{4.5, 0, 0}}), 0.0, 1e-12);  // the rim: B/2
  for (const auto& patch : c.patches)
    if (patch.name == "base") {
      EXPECT_NEAR(norm(patch.nearest(inside) - Vec3{{4.5, 0, 0}}), 0.0, 1e-12);
    }
  EXPECT_DOUBLE_EQ(c.half_width_at(10.0), 7.0);
}

TEST(HopperGeometry, ConeMeetsCylinderAtTheTransition3D) {
  const double alpha = 19.0;
  const Container<3> c = build_hopper<3>({14.0, 9.0, alpha, 50.0});
  const double transition = 2.5 / std::tan(alpha * std::numbers::pi / 180);
  EXPECT_NEAR(c.transition_height(), transition, 1e-12);
  // A point outside the junction: cone and cylinder give the same nearest point (the rim).
  Vec3 corner_out{{8.0, 0, transition}};
  Vec3 on_cone{}, on_cylinder{};
  for (const auto& patch : c.patches) {
    if (patch.name == "cone") on_cone = patch.nearest(corner_out);
    if (patch.name == "cylinder") on_cylinder = patch.nearest(corner_out);
  }
  EXPECT_NEAR(norm(on_cone - on_cylinder), 0.0, 1e-12);
  EXPECT_NEAR(on_cone[0], 7.0, 1e-12);
  // The cone's radius grows from B/2 at the outlet at tan α per unit height.
  EXPECT_NEAR(c.half_width_at(1.0), 4.5 + std::tan(alpha * std::numbers::pi / 180), 1e-12);
}

TEST(HopperGeometry, Wedge2DSlotIsBWideAndMeetsTheWalls) {
  const Container<2> c = build_hopper<2>({17.0, 10.0, 19.0, 115.0});
  const double transition = 3.5 / std::tan(19.0 * std::numbers::pi / 180);
  Vec2 gate_a{}, gate_b{}, wedge_top{}, wall_bottom{};
  for (const auto& patch : c.patches) {
    const Segment& s = std::get<Segment>(patch.shape);
    if (patch.is_gate) gate_a = s.a, gate_b = s.b;
    if (patch.name == "wedge_right") wedge_top = s.b;
    if (patch.name == "wall_right") wall_bottom = s.a;
  }
  EXPECT_NEAR(norm(gate_b - gate_a), 10.0, 1e-12);
  EXPECT_NEAR(norm(wedge_top - wall_bottom), 0.0, 1e-12);
  EXPECT_NEAR(wedge_top[1], transition, 1e-12);
  EXPECT_NEAR(wedge_top[0], 8.5, 1e-12);
}

// A particle resting on the closed gate right over the orifice rim touches the gate and the
// base at the same point: one contact, the same force as on a plain floor (SPEC §4).
template <int D>
void check_shared_edge_is_one_contact() {
  Settings s = scenes::small_hopper(D);
  s.fill.method = FillMethod::none;
  s.count = 0;
  s.open = 100;
  s.stop = 200;
  s.gravity.assign(D, 0.0);
  auto force_at = [&](double lateral) {
    Simulation<D> sim(s);
    Vec<D> x{};
    x[0] = lateral;
    x[D - 1] = 0.45;
    sim.add_particle(x, Vec<D>{}, Spin<D>{}, 1.0);
    sim.step();
    return sim.particles().force[0][D - 1];
  };
  const double rim = 0.5 * s.hopper.orifice;
  const double on_floor = force_at(rim + 1.0), on_gate = force_at(rim - 1.0), on_rim = force_at(rim);
  EXPECT_GT(on_floor, 0.0);
  EXPECT_NEAR(on_gate, on_floor, 1e-9);
  EXPECT_NEAR(on_rim, on_floor, 1e-9);
}
TEST(WallContacts, SharedEdgeIsOneContact2D) { check_shared_edge_is_one_contact<2>(); }
TEST(WallContacts, SharedEdgeIsOneContact3D) { check_shared_edge_is_one_contact<3>(); }

// ------------------------------------------------------------------ the experiment
// With `feed`, the inserter goes on after t_open and keeps the hopper topped up (fill.feed).
template <int D>
void check_mass_conservation(bool feed = false) {
  Settings s = scenes::small_hopper(D);
  s.fill.feed = feed;
  Simulation<D> sim(s);
  std::size_t checks = 0;
  while (sim.phase() != Phase::done) {
    sim.run_until(sim.time() + 0.5);
    // Every particle inserted is inside or discharged, by count and by mass.
    double inside = 0, inserted = 0;
    std::set<ParticleId> present;
    for (std::size_t i = 0; i < sim.particles().size(); ++i) {
      present.insert(sim.particles().id[i]);
      inserted += sim.particles().mass[i];
      if (!sim.particles().discharged[i]) inside += sim.particles().mass[i];
    }
    for (const auto& e : sim.discharge_events())
      if (!present.count(e.id)) inserted += e.mass;  // removed below the outlet
    ASSERT_EQ(sim.inserted(), sim.particles_inside() + sim.discharge_events().size());
    EXPECT_NEAR(inside + sim.discharged_mass(), inserted, 1e-9 * inserted);
    if (feed && sim.phase() == Phase::discharge) {
      EXPECT_GT(sim.particles_inside(), static_cast<std::size_t>(s.count / 2)) << "t = " << sim.time();
    }
    ++checks;
  }
  if (feed)
    EXPECT_GT(sim.inserted(), static_cast<std::uint64_t>(s.count) + sim.discharge_events().size() / 2);
  else
    EXPECT_EQ(sim.inserted(), static_cast<std::uint64_t>(s.count));
  EXPECT_GT(sim.discharge_events().size(), static_cast<std::size_t>(s.count / 3)) << "the hopper discharges";
  std::set<ParticleId> ids;
  for (const auto& e : sim.discharge_events()) {
    EXPECT_GE(e.time, s.open);
    EXPECT_TRUE(ids.insert(e.id).second) << "particle " << e.id << " counted twice";
  }
  EXPECT_GT(checks, 5u);
}
TEST(Experiment, MassIsConserved2D) { check_mass_conservation<2>(); }
TEST(Experiment, MassIsConserved3D) { check_mass_conservation<3>(); }
TEST(Experiment, FedHopperStaysFullAndConservesMass2D) { check_mass_conservation<2>(true); }
TEST(Experiment, FedHopperStaysFullAndConservesMass3D) { check_mass_conservation<3>(true); }

}  // namespace
}  // namespace hopperdem

namespace hopperdem {
namespace {

// The other ways to start: en-masse lattice release, particles from a file, the fixed slab.
TEST(Experiment, LatticeReleasePlacesEveryParticleAtOnce) {
  Settings s = scenes::small_hopper(3);
  s.fill.method = FillMethod::lattice;
  s.fill.lattice_spacing = 1.25;
  s.fill.lattice_bottom = 5.0;
  Simulation<3> sim(s);
  EXPECT_EQ(sim.inserted(), static_cast<std::uint64_t>(s.count));
  EXPECT_EQ(sim.phase(), Phase::settle);
  for (std::size_t i = 0; i < sim.particles().size(); ++i)
    for (std::size_t j = i + 1; j < sim.particles().size(); ++j)
      ASSERT_GE(norm(sim.particles().position[i] - sim.particles().position[j]), 1.25 - 1e-9);
  sim.run_until(2.0);  // falls without blowing up
}

TEST(Experiment, FixedSlabInsertsAtTheTop) {
  Settings s = scenes::small_hopper(2);
  s.fill.slab = SlabPlacement::top;
  Simulation<2> sim(s);
  ASSERT_GT(sim.particles().size(), 0u);
  for (const auto& x : sim.particles().position) EXPECT_GT(x[1], s.hopper.height - s.fill.thickness - 1.0);
}

// A central feed (fill.feed_width) inserts within its width about the axis and pours a heap:
// the bed stands higher at the axis than at the walls.
template <int D>
void check_central_feed() {
  Settings s = scenes::small_hopper(D);
  s.fill.feed_width = D == 2 ? 5.0 : 4.0;  // the slab narrowed to about 4 and 3 particles across
  s.fill.rate = D == 2 ? 10 : 40;
  s.open = D == 2 ? 16.0 : 12.0;
  Simulation<D> sim(s);
  ParticleId checked = 0;  // ids below this were looked at just after their burst
  double axis_top = 0, wall_top = 0;
  for (int burst = 1; burst * s.fill.interval < s.open - 1.0; ++burst) {
    sim.run_until(burst * s.fill.interval + 1.5 * s.step);  // one step after the burst
    const auto& p = sim.particles();
    ParticleId newest = checked;
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (p.id[i] < checked) continue;
      double lateral2 = 0;
      for (int k = 0; k < D - 1; ++k) lateral2 += p.position[i][k] * p.position[i][k];
      EXPECT_LE(std::sqrt(lateral2), 0.5 * s.fill.feed_width) << "particle " << p.id[i];
      newest = std::max(newest, p.id[i] + 1);
    }
    checked = newest;
  }
  const auto& p = sim.particles();
  for (std::size_t i = 0; i < p.size(); ++i) {
    double lateral2 = 0;
    for (int k = 0; k < D - 1; ++k) lateral2 += p.position[i][k] * p.position[i][k];
    const double r = std::sqrt(lateral2);
    if (r < 1.0) axis_top = std::max(axis_top, p.position[i][D - 1]);
    if (r > 0.5 * s.hopper.diameter - 1.5) wall_top = std::max(wall_top, p.position[i][D - 1]);
  }
  EXPECT_GT(sim.inserted(), static_cast<std::uint64_t>(s.count / 2));  // a narrow slab takes fewer a burst
  EXPECT_GT(axis_top, wall_top + 1.0) << "a heap";
}
TEST(Experiment, CentralFeedPoursAHeap2D) { check_central_feed<2>(); }
TEST(Experiment, CentralFeedPoursAHeap3D) { check_central_feed<3>(); }

TEST(Experiment, ParticlesFromFileOutsideTheContainerAreRejected) {
  const auto path = std::filesystem::temp_directory_path() / "hopperdem_outside.csv";
  std::ofstream(path) << "id,x,y,vx,vy,omega,diameter\n1,0,5,0,0,0,1\n2,40,5,0,0,0,1\n";
  Settings s = scenes::small_hopper(2);
  s.fill.method = FillMethod::file;
  s.fill.file = path.string();
  try {
    Simulation<2> sim(s);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("particle 2"), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace hopperdem

namespace hopperdem {
namespace {

// The bounding test never rejects a patch that is within reach (checked against the exact
// nearest point over random points around every patch of both hoppers and both boxes).
template <int D>
void check_may_touch_is_conservative(const Container<D>& c) {
  std::mt19937_64 random(17);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::size_t near = 0;
  for (int n = 0; n < 20000; ++n) {
    Vec<D> x;
    for (int k = 0; k < D; ++k) x[k] = 0.5 * (c.upper[k] + c.lower[k]) + 0.6 * (c.upper[k] - c.lower[k]) * unit(random);
    for (const auto& patch : c.patches) {
      const double reach = 0.6, distance = norm(patch.nearest(x) - x);
      if (distance < reach) {
        ++near;
        ASSERT_TRUE(patch.may_touch(x, reach)) << patch.name;
      }
    }
  }
  EXPECT_GT(near, 100u);
}
TEST(WallContacts, BoundingTestIsConservative) {
  check_may_touch_is_conservative(build_hopper<2>({17, 10, 19, 30}));
  check_may_touch_is_conservative(build_hopper<3>({14, 9, 19, 20}));
  check_may_touch_is_conservative(build_hopper<3>({14, 9, 90, 20}));
  check_may_touch_is_conservative(build_box<2>({10, 10, 10}));
  check_may_touch_is_conservative(build_box<3>({6, 8, 10}));
}

}  // namespace
}  // namespace hopperdem

namespace hopperdem {
namespace {

// Threads: a run is the same bit for bit on any thread count; particle sorting on or off
// (another order of the pair list) changes only rounding.
template <int D>
Simulation<D> settled(int threads, int sort_interval = 20) {
  return short_settling_run<D>([&](Settings& s) {
    s.threads = threads;
    s.sort_interval = sort_interval;
  });
}

template <int D>
void check_thread_independence() {
  const Simulation<D> one = settled<D>(1), two = settled<D>(2), three = settled<D>(3), unsorted = settled<D>(2, 0);
  ASSERT_GT(one.particles().size(), 50u);
  EXPECT_EQ(largest_difference(one.particles(), two.particles()), 0.0);
  EXPECT_EQ(largest_difference(one.particles(), three.particles()), 0.0);
  EXPECT_LT(largest_difference(two.particles(), unsorted.particles()), 1e-6);
  EXPECT_EQ(one.counters().contacts, two.counters().contacts);
}
TEST(Threads, ResultsIndependentOfThreadCount2D) { check_thread_independence<2>(); }
TEST(Threads, ResultsIndependentOfThreadCount3D) { check_thread_independence<3>(); }

}  // namespace
}  // namespace hopperdem
