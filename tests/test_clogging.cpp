// Clogging (issue 13): the detection of a clog against constructed beds (an arch is one, a bed
// in motion or with nothing over the outlet is not), the restart, and the statistics on
// synthetic avalanche lists and mean sizes of known laws.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "hopperdem/io/archive.hpp"
#include "hopperdem/measure/clogging.hpp"
#include "scenes.hpp"

namespace hopperdem {
namespace {

using scenes::arch_hopper;
using scenes::place_arch;

void open_with_witness(Simulation<2>& sim) {
  scenes::open_with_witness(sim);
  ASSERT_EQ(sim.phase(), Phase::discharge);
}

TEST(Clogging, AHandPlacedArchIsFoundAndMovedToTheTop) {
  const Settings s = arch_hopper();
  Simulation<2> sim(s);
  open_with_witness(sim);
  const double placed = sim.time();
  place_arch(sim);
  sim.run_until(placed + 0.9);
  EXPECT_TRUE(sim.clogs().empty()) << "found before the quiet time";
  EXPECT_TRUE(sim.discharge_events().empty()) << "the arch should hold";
  sim.run_until(placed + 1.2);
  ASSERT_EQ(sim.clogs().size(), 1u);
  const ClogEvent& clog = sim.clogs()[0];
  EXPECT_NEAR(clog.flow_stopped, s.open, s.step);  // nothing ever left: the flow "stopped" at t_open
  EXPECT_NEAR(clog.detected, s.open + s.clogging.quiet_time, 0.05 + 2 * s.step);
  EXPECT_EQ(clog.avalanche, 0u);
  EXPECT_EQ(clog.moved, 3u);
  // The same three particles, put back above the outlet's region with their ids; the witness stays.
  const auto& p = sim.particles();
  ASSERT_EQ(p.size(), 4u);
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.id[i] != 0) {
      EXPECT_GT(norm(p.position[i]), 0.5 * s.hopper.orifice + s.clogging.arch_margin);
    }
  EXPECT_EQ(sim.inserted(), 4u);  // moved, not inserted again
  EXPECT_EQ(sim.particles_inside(), 4u);
}

TEST(Clogging, ABedInMotionIsNotAClogThoughNothingLeaves) {
  // A column of discs released 15σ over the outlet: nothing leaves for 5 time units, but the
  // bed moves, so no clog; then they fall through the 3σ outlet.
  Settings s = arch_hopper();
  s.hopper.orifice = 3.0;
  Simulation<2> sim(s);
  open_with_witness(sim);
  for (int k = 0; k < 5; ++k) sim.add_particle({{0.0, 15.0 + 1.2 * k}}, {}, 0.0, 1.0);
  sim.run_until(5.0);
  EXPECT_TRUE(sim.discharge_events().empty());
  sim.run_until(12.0);
  EXPECT_TRUE(sim.clogs().empty());
  EXPECT_EQ(sim.discharge_events().size(), 5u);
}

TEST(Clogging, ABedAtRestAwayFromTheOutletIsNotAClog) {
  Settings s = arch_hopper();
  Simulation<2> sim(s);
  open_with_witness(sim);
  // Two on the base beside the outlet, the first within the arch's reach but not over the opening.
  sim.add_particle({{1.3, 0.5}}, {}, 0.0, 1.0);
  sim.add_particle({{2.35, 0.5}}, {}, 0.0, 1.0);
  sim.run_until(4.0);
  EXPECT_TRUE(sim.clogs().empty());
  ASSERT_EQ(sim.particles().size(), 3u);
  const double reach = 0.5 * s.hopper.orifice + s.clogging.arch_margin;
  for (std::size_t i = 0; i < 3; ++i)  // the first stayed in the arch's reach: the test is of the ball
    if (sim.particles().id[i] == 1) {
      EXPECT_LT(norm(sim.particles().position[i]), reach);
    }
}

TEST(Clogging, AFreelyFlowingHopperNeverClogs) {
  Settings s = scenes::small_hopper(2);  // B = 6σ
  s.clogging.enabled = true;
  s.clogging.quiet_time = 0.5;
  s.stop = 40.0;
  Simulation<2> sim(s);
  sim.run_until(s.stop);
  EXPECT_TRUE(sim.clogs().empty());
  EXPECT_GT(sim.discharge_events().size(), 100u);
  // What is left rests on the base beside the opening (the flat bottom's dead zone), not over it.
  const auto& p = sim.particles();
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!p.discharged[i]) {
      EXPECT_GT(std::abs(p.position[i][0]), 0.5 * s.hopper.orifice) << "particle " << p.id[i];
    }
}

TEST(Clogging, ARunThatClogsResumesBitForBit) {
  // Arches over a 1.6σ outlet, broken and formed again: a checkpoint mid-way restores the
  // moving particles and the clog bookkeeping.
  const Settings s = arch_hopper();
  Simulation<2> whole(s), first(s);
  for (Simulation<2>* sim : {&whole, &first}) {
    open_with_witness(*sim);
    place_arch(*sim);
  }
  first.run_until(1.04);  // just after the first clog, the arch's particles on their way up
  ASSERT_EQ(first.clogs().size(), 1u);
  io::ArchiveWriter saved;
  first.save(saved);
  io::ArchiveReader reader(saved.bytes(), "memory");
  Simulation<2> resumed(s, reader);
  whole.run_until(8.0);
  resumed.run_until(8.0);
  ASSERT_EQ(whole.clogs().size(), resumed.clogs().size());
  for (std::size_t k = 0; k < whole.clogs().size(); ++k) {
    EXPECT_EQ(whole.clogs()[k].detected, resumed.clogs()[k].detected);
    EXPECT_EQ(whole.clogs()[k].avalanche, resumed.clogs()[k].avalanche);
  }
  ASSERT_EQ(whole.particles().size(), resumed.particles().size());
  for (std::size_t i = 0; i < whole.particles().size(); ++i)
    EXPECT_EQ(whole.particles().position[i], resumed.particles().position[i]);
}

TEST(ClogStatistics, AnExponentialSampleGivesItsScale) {
  std::mt19937_64 random(11);
  std::exponential_distribution<double> draw(1.0 / 40.0);
  std::vector<double> sizes;
  for (int k = 0; k < 4000; ++k) sizes.push_back(std::floor(draw(random)));  // whole particles
  const AvalancheStatistics a = avalanche_statistics(sizes);
  EXPECT_EQ(a.count, 4000u);
  // floor of an exponential of scale 40: mean 1/(e^{1/40} − 1) = 39.5
  EXPECT_NEAR(a.mean, 1.0 / std::expm1(1.0 / 40.0), 4 * a.standard_error);
  EXPECT_NEAR(a.median, 40.0 * std::log(2.0), 2.0);
  EXPECT_NEAR(a.tail.scale, 40.0, 4.0);  // memoryless: the tail above the median has the same scale
  EXPECT_GT(a.tail.r2, 0.98);
}

TEST(ClogStatistics, TooFewSizesGiveNoTail) {
  const AvalancheStatistics a = avalanche_statistics({5, 5, 5, 5});
  EXPECT_EQ(a.mean, 5.0);
  EXPECT_EQ(a.standard_error, 0.0);
  EXPECT_TRUE(std::isnan(a.tail.scale));
  EXPECT_TRUE(std::isnan(avalanche_statistics({}).mean));
}

TEST(ClogStatistics, APowerLawDivergenceIsRecovered) {
  std::vector<double> ratio{3.0, 3.5, 4.0, 4.5, 5.0}, mean;
  for (const double r : ratio) mean.push_back(3.0 * std::pow(6.0 - r, -1.5));
  const PowerLawFit fit = fit_power_law_divergence(ratio, mean);
  ASSERT_TRUE(fit.diverges);
  EXPECT_NEAR(fit.critical_ratio, 6.0, 1e-4);
  EXPECT_NEAR(fit.exponent, 1.5, 1e-3);
  EXPECT_NEAR(fit.amplitude, 3.0, 1e-2);
  EXPECT_NEAR(fit.r2, 1.0, 1e-9);
  EXPECT_EQ(fit.degrees_of_freedom, 2);
  // The exponential's fit to the same means is worse.
  EXPECT_LT(fit_exponential_growth(ratio, mean, 2).r2, 0.999);
}

TEST(ClogStatistics, AnExponentialGrowthIsRecoveredAndHasNoFiniteDivergence) {
  std::vector<double> ratio{2.0, 2.5, 3.0, 3.5}, mean;
  for (const double r : ratio) mean.push_back(2.0 * std::exp(0.3 * r * r));
  const ExponentialGrowthFit fit = fit_exponential_growth(ratio, mean, 2);
  EXPECT_NEAR(fit.rate, 0.3, 1e-12);
  EXPECT_NEAR(fit.amplitude, 2.0, 1e-10);
  EXPECT_NEAR(fit.r2, 1.0, 1e-12);
  EXPECT_EQ(fit.degrees_of_freedom, 2);
  // exp(C R²) is log-convex, so a power law fits it too, with a divergence far beyond the data;
  // log-concave means (exp(C √R)) have no finite divergence at all.
  std::vector<double> concave;
  for (const double r : ratio) concave.push_back(std::exp(2.0 * std::sqrt(r)));
  EXPECT_FALSE(fit_power_law_divergence(ratio, concave).diverges);
  EXPECT_FALSE(fit_power_law_divergence({1, 2}, {1, 2}).diverges);  // fewer than three
}

}  // namespace
}  // namespace hopperdem
