// Size distributions (particles/sizes.hpp, issue 13): the fractions drawn against the fractions
// set, within sampling error; mass fractions turned into number fractions; the truncated
// lognormal's bounds and mean; SPEC's uniform draw unchanged; and a bidisperse hopper whose
// inserted species have the set shares and whose every species is conserved through discharge.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "hopperdem/measure/segregation.hpp"
#include "hopperdem/particles/sizes.hpp"
#include "scenes.hpp"

namespace hopperdem {
namespace {

// Four standard errors of a share p estimated from n draws.
double sampling_error(double p, double n) { return 4.0 * std::sqrt(p * (1 - p) / n); }

TEST(Sizes, DiscreteByNumberDrawsTheSetShares) {
  SizeDistribution d;
  d.kind = SizeKind::discrete;
  d.sizes = {1.0, 0.5, 0.7};
  d.number_fractions = {0.3, 0.6, 0.1};
  std::mt19937_64 random(1);
  const int n = 40000;
  std::vector<int> count(3, 0);
  for (int k = 0; k < n; ++k) {
    const auto draw = d.draw(random);
    ASSERT_EQ(draw.diameter, d.sizes[draw.species]);
    ++count[draw.species];
  }
  for (int s = 0; s < 3; ++s)
    EXPECT_NEAR(count[s] / double(n), d.number_fractions[s], sampling_error(d.number_fractions[s], n)) << s;
  EXPECT_DOUBLE_EQ(d.smallest(), 0.5);
  EXPECT_DOUBLE_EQ(d.mean_diameter(), 0.3 + 0.3 + 0.07);
}

// Equal masses of spheres of σ and σ/2: eight small ones per large one (n ∝ w/d³), and the
// draws' mass shares come back to a half each.
TEST(Sizes, MassFractionsBecomeNumberFractions) {
  const auto n3 = number_fractions_from_mass({1.0, 0.5}, {0.5, 0.5}, 3);
  EXPECT_NEAR(n3[0], 1.0 / 9.0, 1e-15);
  EXPECT_NEAR(n3[1], 8.0 / 9.0, 1e-15);
  const auto n2 = number_fractions_from_mass({1.0, 0.5}, {1.0, 3.0}, 2);  // discs: d²
  EXPECT_NEAR(n2[0], 1.0 / 13.0, 1e-15);
  SizeDistribution d;
  d.kind = SizeKind::discrete;
  d.sizes = {1.0, 0.5};
  d.number_fractions = n3;
  std::mt19937_64 random(2);
  double mass[2] = {0, 0};
  for (int k = 0; k < 90000; ++k) {
    const auto draw = d.draw(random);
    mass[draw.species] += std::pow(draw.diameter, 3);
  }
  EXPECT_NEAR(mass[0] / (mass[0] + mass[1]), 0.5, 0.02);  // 10 000 large ones: their share to ~1 %
}

TEST(Sizes, TruncatedLognormalStaysInItsBoundsWithItsMean) {
  SizeDistribution d;
  d.kind = SizeKind::lognormal;
  d.median = 0.7;
  d.spread = 1.3;
  d.smallest_size = 0.5;
  std::mt19937_64 random(3);
  const int n = 40000;
  double sum = 0, sum2 = 0;
  int below_median = 0;
  for (int k = 0; k < n; ++k) {
    const double x = d.draw(random).diameter;
    ASSERT_GE(x, 0.5);
    ASSERT_LE(x, 1.0);
    sum += x;
    sum2 += x * x;
    below_median += x < 0.7;
  }
  const double mean = sum / n, error = 4.0 * std::sqrt((sum2 / n - mean * mean) / n);
  EXPECT_NEAR(mean, d.mean_diameter(), error);
  EXPECT_GT(below_median, 0.3 * n);  // the truncation cuts both tails, the lower more
}

// The mean volume the memory estimate counts centres by: E[d^3] of every kind against the mean
// of its draws, within four standard errors.
TEST(Sizes, MeanPowersAreThoseOfTheDraws) {
  SizeDistribution uniform, discrete, lognormal;
  uniform.polydispersity = 0.3;
  discrete.kind = SizeKind::discrete;
  discrete.sizes = {1.0, 0.5};
  discrete.number_fractions = number_fractions_from_mass(discrete.sizes, {0.7, 0.3}, 3);
  lognormal.kind = SizeKind::lognormal;
  lognormal.median = 0.7;
  lognormal.spread = 1.3;
  for (const SizeDistribution* d : {&uniform, &discrete, &lognormal}) {
    std::mt19937_64 random(11);
    const int n = 40000;
    double sum = 0, sum2 = 0;
    for (int k = 0; k < n; ++k) {
      const double volume = std::pow(d->draw(random).diameter, 3);
      sum += volume;
      sum2 += volume * volume;
    }
    const double mean = sum / n, error = 4.0 * std::sqrt((sum2 / n - mean * mean) / n);
    EXPECT_NEAR(d->mean_power(3), mean, error) << "kind " << static_cast<int>(d->kind);
  }
  SizeDistribution one;
  one.polydispersity = 0.0;
  EXPECT_DOUBLE_EQ(one.mean_power(3), 1.0);
  EXPECT_DOUBLE_EQ(discrete.mean_power(1), discrete.mean_diameter());
}

// SPEC's uniform δ takes one number per particle exactly as the runs before mixtures did.
TEST(Sizes, UniformDrawIsSpecsSpread) {
  SizeDistribution d;
  d.polydispersity = 0.1;
  std::mt19937_64 a(4), b(4);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int k = 0; k < 100; ++k) EXPECT_EQ(d.draw(a).diameter, 1.0 - 0.1 * unit(b));
  EXPECT_DOUBLE_EQ(d.smallest(), 0.9);
  EXPECT_DOUBLE_EQ(d.mean_diameter(), 0.95);
}

// A 2:1 bidisperse 2D hopper filled gradually: the inserted species' shares are the set ones
// within sampling error (sizes are drawn before places, and nearly none is put off), and
// through discharge every species is conserved: inserted = still inside + discharged.
TEST(Sizes, BidisperseHopperInsertsTheSharesAndConservesEachSpecies) {
  Settings s = scenes::small_hopper(2);
  s.count = 400;
  s.fill.rate = 30;
  s.open = 16.0;
  s.stop = 24.0;
  s.sizes.kind = SizeKind::discrete;
  s.sizes.sizes = {1.0, 0.5};
  s.sizes.number_fractions = number_fractions_from_mass(s.sizes.sizes, {0.5, 0.5}, 2);  // 1 : 4 by number
  Simulation<2> sim(s);
  sim.run_until(s.stop);
  // A particle put off keeps its size for the next burst, so put-offs (none with g++'s build)
  // do not shift the shares.
  EXPECT_LT(sim.insertion_shortfall(), 10u);
  const auto& inserted = sim.inserted_by_species();
  ASSERT_EQ(inserted.size(), 2u);
  EXPECT_EQ(inserted[0] + inserted[1], 400u);
  EXPECT_NEAR(inserted[0] / 400.0, 0.2, sampling_error(0.2, 400));
  std::vector<std::uint64_t> inside(2, 0), out(2, 0);
  const auto& p = sim.particles();
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_EQ(p.diameter[i], s.sizes.sizes[p.species[i]]);
    if (!p.discharged[i]) ++inside[p.species[i]];
  }
  for (const auto& e : sim.discharge_events()) ++out[e.species];
  EXPECT_GT(out[0], 0u);
  EXPECT_GT(out[1], 0u);
  for (int k = 0; k < 2; ++k) EXPECT_EQ(inside[k] + out[k], inserted[k]) << "species " << k;
}

// A narrow central feed puts off many particles (the large ones more often: they need more
// room). Each keeps the size it drew for a later burst, so the mixture inserted is still the
// one set; were they drawn anew, the fines' share would grow with every put-off.
TEST(Sizes, PutOffParticlesKeepTheirSizeSoTheMixtureHolds) {
  Settings s = scenes::small_hopper(2);
  s.count = 300;
  s.fill.rate = 20;
  s.fill.feed_width = 4.0;
  s.open = 40.0;
  s.stop = 40.5;
  s.step = 0.0008;
  s.sizes.kind = SizeKind::discrete;
  s.sizes.sizes = {1.0, 0.5};
  s.sizes.number_fractions = {0.5, 0.5};
  Simulation<2> sim(s);
  sim.run_until(s.open);
  EXPECT_GT(sim.insertion_shortfall(), 100u);  // the test's condition: many put off
  const auto& inserted = sim.inserted_by_species();
  ASSERT_EQ(inserted.size(), 2u);
  const double n = static_cast<double>(inserted[0] + inserted[1]);
  EXPECT_GT(n, 200.0);
  EXPECT_NEAR(inserted[0] / n, 0.5, sampling_error(0.5, n));  // 4 standard errors
}

// The segregation curve on made-up discharges of 400 discs, 200 of σ and 200 of σ/2 (a fifth of
// the mass): all the fines first gives a ratio of 5 in the first fifth of the mass and 0 after,
// far above random orders' index; the species alternating keeps the composition in every bin
// (to the one disc a bin's edge may split), below it.
TEST(Segregation, CurveAndIndexOfKnownDischarges) {
  SizeDistribution d;
  d.kind = SizeKind::discrete;
  d.sizes = {1.0, 0.5};
  d.number_fractions = {0.5, 0.5};
  const double small = particle_mass<2>(0.5), large = particle_mass<2>(1.0);
  std::vector<DischargeEvent> fines_first, alternating;
  for (int k = 0; k < 400; ++k) {
    const int species = k < 200 ? 1 : 0;
    fines_first.push_back({static_cast<ParticleId>(k), 1.0 + k, species ? small : large, 0.0, species});
    alternating.push_back({static_cast<ParticleId>(k), 1.0 + k, k % 2 ? small : large, 0.0, k % 2});
  }
  const auto first = discharge_segregation<2>(fines_first, d, {200, 200});
  EXPECT_EQ(first["fines_species"], 1);
  EXPECT_NEAR(first["fines_mass_fraction"].get<double>(), 0.2, 1e-12);
  EXPECT_NEAR(first["curve"][0]["fines_ratio"].get<double>(), 5.0, 1e-9);  // 250 mass units of fines lead
  EXPECT_NEAR(first["curve"][9]["fines_ratio"].get<double>(), 0.0, 1e-12);
  EXPECT_GT(first["index"].get<double>(), 5 * first["index_of_random_order"].get<double>());  // 2.0 against 0.23
  const auto even = discharge_segregation<2>(alternating, d, {200, 200});
  EXPECT_LT(even["index"].get<double>(), even["index_of_random_order"].get<double>());
  for (const auto& point : even["curve"]) EXPECT_NEAR(point["fines_ratio"].get<double>(), 1.0, 0.05);
  EXPECT_NEAR(even["discharged_fraction"].get<double>(), 1.0, 1e-12);
}

}  // namespace
}  // namespace hopperdem
