// The vector pair pass and wall batches (contact/pair_kernel.hpp) against the scalar loops over
// contact_force: the same forces, torques, histories (pair and wall) and counters to the last
// bit, for every normal law and tangential model, in 2D and 3D, under every convention, on one
// thread and on two.
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <string>

#include <hwy/targets.h>

#include "hopperdem/contact/pair_kernel.hpp"
#include "hopperdem/sim/simulation.hpp"
#include "contact_cases.hpp"
#include "scenes.hpp"

namespace hopperdem {
namespace {

using contact_cases::Case;
using contact_cases::cases;

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

// A packed hopper discharging for `steps` steps (contacts made, slid, broken and deleted, the
// list rebuilt and renumbered by removals) with the vector pass and without.
template <int D>
void expect_same_bits(const Case& c, int threads = 1) {
  auto scene = scenes::packed_hopper<D>(D == 3 ? 800 : 400, D == 3 ? 5.0 : 6.0, threads);
  Settings& s = scene.settings;
  const int steps = contact_cases::apply(c, s);
  s.sort_interval = 3;
  Settings scalar = s;
  scalar.vector_pass = false;
  Simulation<D> fast(s), reference(scalar);
  contact_cases::throw_in(scene, fast, reference);
  std::uint64_t sliding = 0, limited = 0;
  for (int step = 0; step < steps; ++step) {
    fast.step();
    reference.step();
    const ContactCounters &a = fast.counters(), &b = reference.counters();
    ASSERT_EQ(a.contacts, b.contacts) << c.name << ", step " << step;
    ASSERT_EQ(a.sliding, b.sliding) << c.name << ", step " << step;
    ASSERT_EQ(a.damping_limited, b.damping_limited) << c.name << ", step " << step;
    ASSERT_EQ(a.largest_overlap, b.largest_overlap) << c.name << ", step " << step;
    ASSERT_EQ(a.largest_normal_force, b.largest_normal_force) << c.name << ", step " << step;
    ASSERT_EQ(a.largest_tangential_force2, b.largest_tangential_force2) << c.name << ", step " << step;
    sliding += a.sliding;
    limited += a.damping_limited;
  }
  const Particles<D>&p = fast.particles(), &q = reference.particles();
  EXPECT_TRUE(same_bits(p.position, q.position)) << c.name;
  EXPECT_TRUE(same_bits(p.velocity, q.velocity)) << c.name;
  EXPECT_TRUE(same_bits(p.angular_velocity, q.angular_velocity)) << c.name;
  EXPECT_TRUE(same_bits(p.force, q.force)) << c.name;
  EXPECT_TRUE(same_bits(p.torque, q.torque)) << c.name;
  EXPECT_TRUE(same_bits(fast.neighbors().contact_history(), reference.neighbors().contact_history())) << c.name;
  EXPECT_TRUE(same_bits(fast.neighbors().contact_rolling(), reference.neighbors().contact_rolling())) << c.name;
  const bool rolling_history = std::holds_alternative<EpsdRolling>(c.rolling);
  EXPECT_EQ(fast.neighbors().contact_rolling().empty(), !rolling_history) << c.name;
  if (rolling_history) {  // the springs were wound: the histories compared are not all zero
    EXPECT_TRUE(std::any_of(fast.neighbors().contact_rolling().begin(), fast.neighbors().contact_rolling().end(),
                            [](const Spin<D>& m) { return spin_norm2(m) > 0.0; }))
        << c.name;
  }
  EXPECT_TRUE(same_bits(fast.neighbors().contact_bond(), reference.neighbors().contact_bond())) << c.name;
  const bool bonds = !std::holds_alternative<NoCohesion>(c.cohesion);
  EXPECT_EQ(fast.neighbors().contact_bond().empty(), !bonds) << c.name;
  if (bonds) {  // some bonds held across a gap (beyond the cut-off): what the cohesion slot adds
    std::size_t beyond = 0;
    const auto& pairs = fast.neighbors().contact_pairs();
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      const double sigma = 0.5 * (p.diameter[pairs[k].i] + p.diameter[pairs[k].j]);
      const double cutoff = hopperdem::cutoff_ratio(c.law) * sigma;
      beyond += fast.neighbors().contact_bond()[k] > 0.0 &&
                norm2(p.position[pairs[k].j] - p.position[pairs[k].i]) > cutoff * cutoff;
    }
    EXPECT_GT(beyond, 0u) << c.name;
  }
  std::size_t wall_contacts = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_EQ(p.wall_history[i].patch, q.wall_history[i].patch) << c.name << ", particle " << i;
    EXPECT_EQ(std::memcmp(p.wall_history[i].displacement.data(), q.wall_history[i].displacement.data(),
                          sizeof(p.wall_history[i].displacement)), 0)
        << c.name << ", particle " << i;
    EXPECT_EQ(std::memcmp(p.wall_history[i].rolling.data(), q.wall_history[i].rolling.data(),
                          sizeof(p.wall_history[i].rolling)), 0)
        << c.name << ", particle " << i;
    EXPECT_EQ(p.wall_history[i].bond, q.wall_history[i].bond) << c.name << ", particle " << i;
    wall_contacts += !p.wall_history[i].empty();
  }
  EXPECT_GT(wall_contacts, 0u) << c.name;  // the wall kernel was exercised
  // The run exercised what it checks: contacts that slid, particles removed.
  EXPECT_GT(sliding, 0u) << c.name;
  EXPECT_LT(p.size(), scene.particles.size()) << c.name;
  if (contact_cases::limited(c)) {
    EXPECT_GT(limited, 0u) << c.name;
  }
}

TEST(VectorPairPass, SameBitsAsTheScalarLoop3D) {
  for (const Case& c : cases()) expect_same_bits<3>(c);
}
TEST(VectorPairPass, SameBitsAsTheScalarLoop2D) {
  for (const Case& c : cases()) expect_same_bits<2>(c);
}
TEST(VectorPairPass, SameBitsAsTheScalarLoopTwoThreads) {
  expect_same_bits<3>({"ci36+mindlin/spec", ContinuousLaw{36.0, 1.2}, MindlinTangential{}, {}}, 2);
  expect_same_bits<3>({"hooke+linear/spec", HookeLaw{500.0}, LinearTangential{}, {}}, 2);
  expect_same_bits<3>({"hertz+mindlin+epsd/spec", HertzLaw{5000.0}, MindlinTangential{}, {}, EpsdRolling{}}, 2);
}

// Every instruction set this build made and this CPU runs (AVX-512, AVX2, SSE4, ...) gives
// the same bits: a run is the same on any machine.
TEST(VectorPairPass, SameBitsOnEveryInstructionSet) {
  const auto targets = hwy::SupportedAndGeneratedTargets();
  EXPECT_GE(targets.size(), 2u);
  for (const std::int64_t target : targets) {
    hwy::SetSupportedTargetsForTest(target);
    SCOPED_TRACE(vector_target());
    expect_same_bits<3>({"ci36+mindlin/spec", ContinuousLaw{36.0, 1.2}, MindlinTangential{}, {}});
    expect_same_bits<2>({"hooke+linear/other", HookeLaw{500.0}, LinearTangential{}, cases()[3].conventions});
    expect_same_bits<3>({"hertz+mindlin+epsd/spec", HertzLaw{5000.0}, MindlinTangential{}, {}, EpsdRolling{}});
    expect_same_bits<2>({"ci36+linear+constant/other", ContinuousLaw{36.0, 1.2}, LinearTangential{},
                         cases()[3].conventions, ConstantRolling{}});
  }
  hwy::SetSupportedTargetsForTest(0);  // back to the CPU's own
}

TEST(VectorPairPass, NamesItsInstructionSet) { EXPECT_NE(std::string(vector_target()), ""); }

}  // namespace
}  // namespace hopperdem
