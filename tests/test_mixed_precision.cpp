// simulation.precision = "mixed" (contact/pair_kernel_mixed.cpp): the mixed pass against the
// double one on a discharging hopper for every law and model, to float's tolerance, and the
// trust issue's guarantees in mixed precision: the same bytes on one thread and two, and on
// every instruction set. The analytic contacts in mixed precision (restitution, energy) are in
// test_dynamics.cpp; a pair straddling two ranks in test_mpi.cpp; resuming in test_checkpoint.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>

#include <hwy/targets.h>

#include "contact_cases.hpp"
#include "hopperdem/contact/pair_kernel.hpp"
#include "hopperdem/errors.hpp"
#include "hopperdem/session/scenario.hpp"
#include "hopperdem/sim/simulation.hpp"
#include "scenes.hpp"

namespace hopperdem {
namespace {

using contact_cases::Case;

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

// The differences between two sets of sums of a quantity (each particle's, or each contact's),
// against the largest sum: the largest, or the one `quantile` of them lie below.
template <class T>
double relative_difference(const std::vector<T>& a, const std::vector<T>& b, double quantile = 1.0) {
  std::vector<double> difference(a.size());
  double largest = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if constexpr (std::is_same_v<T, double>) {
      difference[i] = std::abs(a[i] - b[i]);
      largest = std::max(largest, std::abs(a[i]));
    } else {
      difference[i] = std::sqrt(norm2(a[i] - b[i]));
      largest = std::max(largest, std::sqrt(norm2(a[i])));
    }
  }
  if (difference.empty()) return 0.0;
  const auto at = difference.begin() + static_cast<std::ptrdiff_t>(quantile * static_cast<double>(difference.size() - 1));
  std::nth_element(difference.begin(), at, difference.end());
  return largest > 0.0 ? *at / largest : *at;
}

// A packed hopper, thrown about and discharging, in `precision` on `threads` threads.
template <int D>
Simulation<D> hopper(const Case& c, Precision precision, int threads, int* steps = nullptr) {
  auto scene = scenes::packed_hopper<D>(D == 3 ? 800 : 400, D == 3 ? 5.0 : 6.0, threads);
  Settings& s = scene.settings;
  const int run_steps = contact_cases::apply(c, s);
  if (steps) *steps = run_steps;
  s.precision = precision;
  s.sort_interval = 3;
  Simulation<D> sim(s);
  contact_cases::throw_in(scene, sim);
  return sim;
}

// The mixed pass and the double pass on the same contacts (a discharging hopper's, their
// histories loaded by the double run so far): each particle's force and torque and each
// contact's history agree to float's precision, against the largest of them: 99 % within
// 2e-5 (5e-4 with dashpots at their limit, m_eff/Δt, which turn the velocities' rounding,
// 6e-8 |v|, into a force 1000 times the mass); the rest within 1e-3 (contacts at a branch of
// the model, or where the linear spring's reset cancels γv/k against δ_t).
template <int D>
void expect_close_to_double(const Case& c) {
  Simulation<D> sim = hopper<D>(c, Precision::full_double, 1);
  const Settings& s = sim.settings();
  for (int step = 0; step < 150; ++step) sim.step();
  const Particles<D>& p = sim.particles();
  const NeighborList<D>& list = sim.neighbors();
  ASSERT_GT(sim.counters().contacts, 100u) << c.name;
  std::vector<ParticleRows> rows(p.size());
  pack_rows(p, 0, p.size(), rows.data());
  struct Result {
    std::vector<Vec<D>> force, history;
    std::vector<Spin<D>> torque, rolling;
    std::vector<double> bond;
    ContactCounters counters;
  };
  auto pass = [&](auto run) {
    Result r{std::vector<Vec<D>>(p.size()), list.contact_history(), std::vector<Spin<D>>(p.size()),
             list.contact_rolling(), list.contact_bond(), {}};
    run(PairPass<D>{rows.data(), list.contact_pairs().data(), r.history.data(), r.rolling.data(), r.bond.data(), 0,
                    list.contact_pairs().size(), p.size(), s.law, s.tangential, s.rolling, s.cohesion,
                    s.particle_pair, s.conventions, cutoff_ratio(s.law), s.step,
                    ForceSink<D>{r.force.data(), r.torque.data()}, &r.counters});
    return r;
  };
  const Result mixed = pass([](const PairPass<D>& q) { mixed_pair_pass(q); });
  const Result exact = pass([](const PairPass<D>& q) { vector_pair_pass(q); });
  EXPECT_EQ(mixed.counters.contacts, exact.counters.contacts) << c.name;
  auto expect_close = [&](const auto& a, const auto& b, const char* what) {
    EXPECT_LT(relative_difference(a, b, 0.99), contact_cases::limited(c) ? 5e-4 : 2e-5) << c.name << ": " << what;
    EXPECT_LT(relative_difference(a, b), 1e-3) << c.name << ": " << what;
  };
  expect_close(mixed.force, exact.force, "force");
  expect_close(mixed.torque, exact.torque, "torque");
  expect_close(mixed.history, exact.history, "history");
  expect_close(mixed.rolling, exact.rolling, "rolling");
  EXPECT_TRUE(mixed.bond == exact.bond) << c.name;
  EXPECT_NEAR(mixed.counters.largest_overlap, exact.counters.largest_overlap, 1e-6) << c.name;
  EXPECT_FALSE(same_bits(mixed.force, exact.force)) << c.name << ": not the double pass's bits";
}

TEST(MixedPrecision, CloseToTheDoublePass3D) {
  for (const Case& c : contact_cases::cases()) expect_close_to_double<3>(c);
}
TEST(MixedPrecision, CloseToTheDoublePass2D) {
  for (const Case& c : contact_cases::cases()) expect_close_to_double<2>(c);
}

// The forces are summed in list order in mixed precision too: the same bytes on any thread count.
template <int D>
void expect_same_bytes_on_two_threads(const Case& c) {
  int steps = 0;
  Simulation<D> one = hopper<D>(c, Precision::mixed, 1, &steps), two = hopper<D>(c, Precision::mixed, 2);
  for (int step = 0; step < steps; ++step) {
    one.step();
    two.step();
  }
  EXPECT_LT(one.particles().size(), D == 3 ? 800u : 400u) << "particles left: the run discharged";
  EXPECT_TRUE(same_bits(one.particles().position, two.particles().position)) << c.name;
  EXPECT_TRUE(same_bits(one.particles().velocity, two.particles().velocity)) << c.name;
  EXPECT_TRUE(same_bits(one.particles().angular_velocity, two.particles().angular_velocity)) << c.name;
  EXPECT_TRUE(same_bits(one.neighbors().contact_history(), two.neighbors().contact_history())) << c.name;
}
TEST(MixedPrecision, SameBytesOnTwoThreads) {
  expect_same_bytes_on_two_threads<3>({"ci36+mindlin/spec", ContinuousLaw{36.0, 1.2}, MindlinTangential{}, {}});
  expect_same_bytes_on_two_threads<3>({"hertz+mindlin+epsd+jkr/spec", HertzLaw{5000.0}, MindlinTangential{}, {},
                                       EpsdRolling{}, JkrCohesion{}});
  expect_same_bytes_on_two_threads<2>({"hooke+linear/spec", HookeLaw{500.0}, LinearTangential{}, {}});
}

// Every instruction set this build made and this CPU runs gives the same bits in mixed
// precision too (float lanes of any width round alike; no fused multiply-adds).
TEST(MixedPrecision, SameBitsOnEveryInstructionSet) {
  const Case c{"ci36+linear+constant/spec", ContinuousLaw{36.0, 1.2}, LinearTangential{}, {}, ConstantRolling{}};
  auto run = [&](auto dimension) {
    constexpr int D = decltype(dimension)::value;
    Simulation<D> sim = hopper<D>(c, Precision::mixed, 1);
    for (int step = 0; step < 150; ++step) sim.step();
    return std::pair{sim.particles().position, sim.neighbors().contact_history()};
  };
  const auto targets = hwy::SupportedAndGeneratedTargets();
  EXPECT_GE(targets.size(), 2u);
  hwy::SetSupportedTargetsForTest(targets.front());
  const auto first3 = run(std::integral_constant<int, 3>{});
  const auto first2 = run(std::integral_constant<int, 2>{});
  for (const std::int64_t target : targets) {
    hwy::SetSupportedTargetsForTest(target);
    SCOPED_TRACE(vector_target());
    const auto now3 = run(std::integral_constant<int, 3>{});
    const auto now2 = run(std::integral_constant<int, 2>{});
    EXPECT_TRUE(same_bits(now3.first, first3.first) && same_bits(now3.second, first3.second));
    EXPECT_TRUE(same_bits(now2.first, first2.first) && same_bits(now2.second, first2.second));
  }
  hwy::SetSupportedTargetsForTest(0);  // back to the CPU's own
}

TEST(MixedPrecision, NeedsTheVectorPass) {
  const std::string text = "[simulation]\nprecision = \"mixed\"\nvector_pass = false\n";
  try {
    io::parse_scenario(text, "mixed.toml");
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("needs simulation.vector_pass = true"), std::string::npos) << e.what();
  }
  EXPECT_EQ(io::parse_scenario("[simulation]\nprecision = \"mixed\"\n", "mixed.toml").settings.precision,
            Precision::mixed);
  EXPECT_EQ(io::parse_scenario("", "double.toml").settings.precision, Precision::full_double);
}

}  // namespace
}  // namespace hopperdem
