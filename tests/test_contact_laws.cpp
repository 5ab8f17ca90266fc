// The normal force laws (SPEC §3.1) against their formulas, their stiffness against a finite
// difference of the force, and their energy against the integral of the force.
#include <gtest/gtest.h>

#include <cmath>

#include "hopperdem/contact/contact_force.hpp"
#include "hopperdem/contact/normal_laws.hpp"

namespace hopperdem {
namespace {

const PairShape kShape{0.95, 0.95 * 0.95 / 4 / 0.95};  // two particles of diameter 0.95: R* = 0.2375

template <class Law>
void expect_consistent(const Law& law, double r) {
  const double h = 1e-8;
  const double finite_difference = -(law.force(r + h, kShape) - law.force(r - h, kShape)) / (2 * h);
  EXPECT_NEAR(law.stiffness(r, kShape), finite_difference, 1e-5 * std::abs(finite_difference) + 1e-6) << "r = " << r;
  const double energy_slope = -(law.energy(r + h, kShape) - law.energy(r - h, kShape)) / (2 * h);
  EXPECT_NEAR(law.force(r, kShape), energy_slope, 1e-5 * std::abs(energy_slope) + 1e-7) << "r = " << r;
}

TEST(HertzLaw, MatchesEquationOneAndFour) {
  const HertzLaw law{50000.0};
  const double overlap = 0.01, r = kShape.sigma - overlap;
  EXPECT_NEAR(law.force(r, kShape), 4.0 / 3.0 * 50000 * std::sqrt(0.2375) * std::pow(overlap, 1.5), 1e-9);
  EXPECT_NEAR(law.stiffness(r, kShape), 2.0 * 50000 * std::sqrt(0.2375 * overlap), 1e-9);
  EXPECT_DOUBLE_EQ(law.cutoff_ratio(), 1.0);
  for (double o : {1e-4, 1e-3, 0.02}) expect_consistent(law, kShape.sigma - o);
}

TEST(ContinuousLaw, GivesOneWeightAtContactDiameter) {
  const ContinuousLaw law{36.0, 1.2};
  EXPECT_NEAR(law.force(kShape.sigma, kShape), 1.0, 1e-12);  // F_N = mg at r = σ_ij (eq. 2)
  EXPECT_NEAR(law.force(0.9 * kShape.sigma, kShape), std::pow(1 / 0.9, 37), 1e-9);
  EXPECT_NEAR(law.stiffness(kShape.sigma, kShape), 37.0 / kShape.sigma, 1e-9);  // eq. 5
  EXPECT_NEAR(law.energy(1.2 * kShape.sigma, kShape), 0.0, 1e-15);             // zero at the cut-off
  for (double r : {0.85, 0.95, 1.1}) expect_consistent(law, r * kShape.sigma);
}

TEST(ContinuousLaw, ForceCriterionCutoffMatchesPaper) {
  // SPEC §3.1: F_cut = 0.1 mg gives σ_c = 1.064 σ for n = 36 and 1.016 σ for n = 144.
  EXPECT_NEAR(ContinuousLaw::ratio_for_cutoff_force(36, 0.1), 1.064, 5e-4);
  EXPECT_NEAR(ContinuousLaw::ratio_for_cutoff_force(144, 0.1), 1.016, 5e-4);
  const ContinuousLaw law{36, ContinuousLaw::ratio_for_cutoff_force(36, 0.1)};
  EXPECT_NEAR(law.force(law.cutoff_ratio() * kShape.sigma, kShape), 0.1, 1e-12);
}

TEST(HookeLaw, IsLinear) {
  const HookeLaw law{500.0};
  EXPECT_NEAR(law.force(kShape.sigma - 0.02, kShape), 10.0, 1e-12);
  EXPECT_DOUBLE_EQ(law.stiffness(0.9, kShape), 500.0);
  for (double o : {1e-3, 0.05}) expect_consistent(law, kShape.sigma - o);
}

TEST(DisplacementRatio, HertzMindlinEstimateGivesPaperValue) {
  // Paper eq. 14: μ = 0.6, ν = 0.3 → δ_R = 0.73.
  EXPECT_NEAR(displacement_ratio_from_hertz_mindlin(0.6, 0.3), 0.73, 0.005);
}

}  // namespace
}  // namespace hopperdem

namespace hopperdem {
namespace {

// The combined response the contact loop uses agrees with the separate formulas.
template <class Law>
void expect_response_matches(const Law& law, double r) {
  const NormalResponse response = normal_response(law, r, kShape);
  EXPECT_NEAR(response.force, law.force(r, kShape), 1e-12 * std::abs(response.force));
  EXPECT_NEAR(response.stiffness, law.stiffness(r, kShape), 1e-12 * std::abs(response.stiffness));
}

TEST(NormalResponse, MatchesForceAndStiffness) {
  expect_response_matches(HertzLaw{50000}, 0.93);
  expect_response_matches(HookeLaw{500}, 0.93);
  expect_response_matches(ContinuousLaw{36, 1.2}, 0.93);
  expect_response_matches(ContinuousLaw{72.5, 1.2}, 1.05);  // non-integral index: std::pow
  EXPECT_NEAR(ContinuousLaw({144, 1.2}).force(0.98, {1.0, 0.25}), std::pow(1 / 0.98, 145), 1e-12 * std::pow(1 / 0.98, 145));
}

}  // namespace
}  // namespace hopperdem
