// The engineering predictions of shared/PHYSICS.md §1–3 against hand-computed values. The expected
// numbers were computed once, independently (python3), and are written out with their arithmetic.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "hopperdem/measure/theory.hpp"

namespace hopperdem::theory {
namespace {

constexpr double kPi = std::numbers::pi;

// The paper's frictions (PHYSICS §2): μ = 0.6, μ_w = 0.3.
constexpr double kMu = 0.6;
constexpr double kMuWall = 0.3;

TEST(JanssenK, PaperFrictionsMatchHandValuesByBothForms) {
  // Independent route: Mohr circle of centre 1 and radius sin φ_i = 0.6/√1.36 = 0.514496 meets the wall
  // line τ = 0.3 σ where 1.09 σ² − 2σ + (1 − sin²φ_i) = 0, i.e. σ_w = (1 ∓ √0.198529)/1.09 =
  // 0.508655 / 1.326208; the horizontal plane is the opposite point, σ_v = 2 − σ_w, so
  // K_A = 0.508655/1.491345 = 0.341071, K_P = 1.326208/0.673792 = 1.968274.
  const double active = janssen_active_k(kMu, kMuWall);
  const double passive = janssen_passive_k(kMu, kMuWall);
  EXPECT_NEAR(active, 0.341071030744, 1e-10);
  EXPECT_NEAR(passive, 1.968273759804, 1e-10);
  EXPECT_NEAR(janssen_k_closed_form(kMu, kMuWall, true), active, 1e-12);
  EXPECT_NEAR(janssen_k_closed_form(kMu, kMuWall, false), passive, 1e-12);
}

TEST(JanssenK, FrictionlessWallGivesRankine) {
  // sin φ_i = 0.514496: Rankine (1 − 0.514496)/(1 + 0.514496) = 0.320572 and its inverse 3.119428.
  EXPECT_NEAR(janssen_active_k(kMu, 0.0), 0.320571545237, 1e-10);
  EXPECT_NEAR(janssen_passive_k(kMu, 0.0), 3.119428454763, 1e-10);
  EXPECT_NEAR(janssen_k_closed_form(kMu, 0.0, true), 0.320571545237, 1e-10);
  EXPECT_NEAR(janssen_k_closed_form(kMu, 0.0, false), 3.119428454763, 1e-10);
}

TEST(JanssenK, FullyRoughWallMakesActiveAndPassiveCoincide) {
  // The wall line is tangent to the circle: σ_w = 1/(1 + μ²), so K = 1/(1 + 2μ²) = 1/1.72 = 0.581395.
  EXPECT_NEAR(janssen_active_k(kMu, kMu), 0.581395348837, 1e-11);
  EXPECT_NEAR(janssen_passive_k(kMu, kMu), 0.581395348837, 1e-11);
  EXPECT_NEAR(janssen_k_closed_form(kMu, kMu, true), 0.581395348837, 1e-11);
  EXPECT_NEAR(janssen_k_closed_form(kMu, kMu, false), 0.581395348837, 1e-11);
}

TEST(JanssenK, RejectsFrictionsWithoutAMohrCircle) {
  EXPECT_THROW(janssen_active_k(0.3, 0.6), std::invalid_argument);
  EXPECT_THROW(janssen_passive_k(0.0, 0.0), std::invalid_argument);
  EXPECT_THROW(janssen_k_closed_form(-0.5, 0.1, true), std::invalid_argument);
  EXPECT_THROW(walker_wall_factor(0.3, 0.6, 0.2, false), std::invalid_argument);
}

// A bin of width D = 10 and bulk density 1 with μ_w = 0.3 and K = 0.4.
constexpr double kWidth = 10.0;
constexpr double kK = 0.4;

TEST(Janssen, CylinderMatchesHandValues) {
  // 3D exponent 4 μ_w K z/D = 0.048 z, prefactor D/(4 μ_w) = 8.333333:
  // z = 1:  8.333333 (1 − e^{−0.048}) = 8.333333 · 0.0468662 = 0.390552
  // z = 10: 8.333333 (1 − e^{−0.48})  = 8.333333 · 0.381217  = 3.176805
  // z = 50: 8.333333 (1 − e^{−2.4})   = 8.333333 · 0.909282  = 7.577350
  EXPECT_NEAR(janssen_wall_normal_stress(3, 1.0, kWidth, kMuWall, kK, 1.0), 0.3905517744, 1e-9);
  EXPECT_NEAR(janssen_wall_normal_stress(3, 1.0, kWidth, kMuWall, kK, 10.0), 3.1768050683, 1e-9);
  EXPECT_NEAR(janssen_wall_normal_stress(3, 1.0, kWidth, kMuWall, kK, 50.0), 7.5773503893, 1e-9);
  // σ_v = σ_w / K: 3.176805/0.4 = 7.942013.
  EXPECT_NEAR(janssen_vertical_stress(3, 1.0, kWidth, kMuWall, kK, 10.0), 7.9420126707, 1e-9);
}

TEST(Janssen, SlotMatchesHandValues) {
  // 2D exponent 2 μ_w K z/D = 0.024 z, prefactor D/(2 μ_w) = 16.666667:
  // z = 1:  16.666667 (1 − e^{−0.024}) = 16.666667 · 0.0237143 = 0.395238
  // z = 10: 16.666667 (1 − e^{−0.24})  = 16.666667 · 0.213372  = 3.556202
  // z = 50: 16.666667 (1 − e^{−1.2})   = 16.666667 · 0.698806  = 11.646763
  EXPECT_NEAR(janssen_wall_normal_stress(2, 1.0, kWidth, kMuWall, kK, 1.0), 0.3952381707, 1e-9);
  EXPECT_NEAR(janssen_wall_normal_stress(2, 1.0, kWidth, kMuWall, kK, 10.0), 3.5562023156, 1e-9);
  EXPECT_NEAR(janssen_wall_normal_stress(2, 1.0, kWidth, kMuWall, kK, 50.0), 11.6467631348, 1e-9);
  EXPECT_NEAR(janssen_vertical_stress(2, 1.0, kWidth, kMuWall, kK, 50.0), 29.1169078370, 1e-9);
}

TEST(Janssen, SaturatesAtTheAsymptote) {
  // ρ_b g D/(4 μ_w) = 10/1.2 = 8.333333 (3D); ρ_b g D/(2 μ_w) = 10/0.6 = 16.666667 (2D). At z = 2000 the
  // exponentials are e^{−96} and e^{−48}, far below double precision of the prefactor.
  EXPECT_NEAR(janssen_wall_normal_stress(3, 1.0, kWidth, kMuWall, kK, 2000.0), 8.333333333333, 1e-9);
  EXPECT_NEAR(janssen_wall_normal_stress(2, 1.0, kWidth, kMuWall, kK, 2000.0), 16.666666666667, 1e-9);
}

TEST(Janssen, ShallowDepthIsHydrostaticTimesK) {
  // z = 0.01: K ρ_b g z = 0.004; the friction correction is a factor 1 − 0.048·0.01/2 ≈ 1 − 2.4e-4.
  for (int dimension : {2, 3}) {
    EXPECT_NEAR(janssen_wall_normal_stress(dimension, 1.0, kWidth, kMuWall, kK, 0.01), 0.004, 0.004 * 1e-3);
  }
}

TEST(Janssen, FrictionlessWallAndEmptyDepthLimits) {
  // μ_w = 0: σ_w = K ρ_b g z = 0.4 · 2 · 3 · 1.5 = 3.6 and σ_v = ρ_b g z = 9, with g = 1.5.
  for (int dimension : {2, 3}) {
    EXPECT_DOUBLE_EQ(janssen_wall_normal_stress(dimension, 2.0, kWidth, 0.0, kK, 3.0, 1.5), 3.6);
    EXPECT_DOUBLE_EQ(janssen_vertical_stress(dimension, 2.0, kWidth, 0.0, kK, 3.0, 1.5), 9.0);
    EXPECT_DOUBLE_EQ(janssen_vertical_stress(dimension, 2.0, kWidth, kMuWall, 0.0, 3.0, 1.5), 9.0);
    EXPECT_EQ(janssen_wall_normal_stress(dimension, 1.0, kWidth, kMuWall, kK, 0.0), 0.0);
    EXPECT_EQ(janssen_wall_normal_stress(dimension, 1.0, kWidth, kMuWall, kK, -1.0), 0.0);
  }
  EXPECT_DOUBLE_EQ(hydrostatic_stress(2.0, 3.0), 6.0);
  EXPECT_DOUBLE_EQ(hydrostatic_stress(2.0, 3.0, 1.5), 9.0);
  EXPECT_EQ(hydrostatic_stress(2.0, -1.0), 0.0);
  EXPECT_THROW(janssen_wall_normal_stress(1, 1.0, kWidth, kMuWall, kK, 1.0), std::invalid_argument);
}

TEST(WalkerWallFactor, EqualsJanssenKAtAVerticalWall) {
  EXPECT_DOUBLE_EQ(walker_wall_factor(kMu, kMuWall, 0.0, true), janssen_active_k(kMu, kMuWall));
  EXPECT_DOUBLE_EQ(walker_wall_factor(kMu, kMuWall, 0.0, false), janssen_passive_k(kMu, kMuWall));
}

TEST(WalkerWallFactor, MatchesAMohrCircleRotationAtTwentyDegrees) {
  // Independent route: take the wall point of the K test (σ_w = 1.326208 passive, 0.508655 active, on the
  // circle of centre 1 and radius 0.514496) and turn it by −(180° − 2α) = −140° on the circle to reach
  // the horizontal plane: F_P = 1.326208/1.005851 = 1.318493, F_A = 0.508655/1.474479 = 0.344972.
  const double alpha = 20.0 * kPi / 180.0;
  EXPECT_NEAR(walker_wall_factor(kMu, kMuWall, alpha, false), 1.318492716934, 1e-9);
  EXPECT_NEAR(walker_wall_factor(kMu, kMuWall, alpha, true), 0.344972384570, 1e-9);
}

// A cone (m = 2) of half-angle 45° (cot α = 1) with μ_w = 0.3 and transition height H = 10.
constexpr double kQuarterPi = kPi / 4;
constexpr double kTop = 10.0;

TEST(SliceStress, EqualsTopStressAtTheTransition) {
  for (double f : {0.5, 1.0, 1.5}) {
    EXPECT_DOUBLE_EQ(slice_vertical_stress(2, 1.0, f, kMuWall, kQuarterPi, kTop, kTop, 3.0), 3.0);
    EXPECT_DOUBLE_EQ(slice_wall_normal_stress(2, 1.0, f, kMuWall, kQuarterPi, kTop, kTop, 3.0), 3.0 * f);
  }
}

TEST(SliceStress, MatchesHandValuesHalfwayDown) {
  // F = 1.5: n = 2 (1.5 · 1.3 − 1) = 1.9; at z = 5, σ₀ = 0: 5/0.9 · (1 − 0.5^{0.9}) = 5.555556 · 0.464113 = 2.578407.
  EXPECT_NEAR(slice_vertical_stress(2, 1.0, 1.5, kMuWall, kQuarterPi, 5.0, kTop, 0.0), 2.5784070485, 1e-9);
  // F = 1: n = 2 (1.3 − 1) = 0.6; 5/(−0.4) · (1 − 0.5^{−0.4}) = −12.5 · (1 − 1.319508) = 3.993849.
  EXPECT_NEAR(slice_vertical_stress(2, 1.0, 1.0, kMuWall, kQuarterPi, 5.0, kTop, 0.0), 3.9938488847, 1e-9);
  // With σ₀ = 3 the top stress adds 3 · 0.5^{1.9} = 3 · 0.267943 = 0.803830; F σ_v = 1.5 · 3.382237 = 5.073356.
  EXPECT_NEAR(slice_vertical_stress(2, 1.0, 1.5, kMuWall, kQuarterPi, 5.0, kTop, 3.0), 2.5784070485 + 0.8038300969,
              1e-9);
  EXPECT_NEAR(slice_wall_normal_stress(2, 1.0, 1.5, kMuWall, kQuarterPi, 5.0, kTop, 3.0),
              1.5 * (2.5784070485 + 0.8038300969), 1e-9);
}

TEST(SliceStress, SatisfiesTheSliceEquation) {
  // dσ_v/dz = n σ_v/z − ρ_b g, checked by a central difference for a wedge: F = 0.8, α = 30°, cot α = √3,
  // n = 0.8 (1 + 0.3√3) − 1 = 0.215692; ρ_b = 1.2, g = 2.
  const double alpha = kPi / 6, f = 0.8, n = f * (1 + kMuWall * std::sqrt(3.0)) - 1;
  const auto sigma = [&](double z) { return slice_vertical_stress(1, 1.2, f, kMuWall, alpha, z, kTop, 4.0, 2.0); };
  for (double z : {1.0, 4.0, 9.0}) {
    const double h = 1e-5;
    EXPECT_NEAR((sigma(z + h) - sigma(z - h)) / (2 * h), n * sigma(z) / z - 1.2 * 2.0, 1e-6) << "z = " << z;
  }
}

TEST(SliceStress, IsContinuousThroughNEqualsOne) {
  // n = 1 needs F · 1.3 = 2 for a wedge at 45°. The limit at z = 5, σ₀ = 3 is
  // 5 ln 2 + 3 · 0.5 = 3.465736 + 1.5 = 4.965736; n = 1 ± 1e-6 differ from it by O(1e-6).
  const double f_one = 2.0 / 1.3;
  EXPECT_NEAR(slice_vertical_stress(1, 1.0, f_one, kMuWall, kQuarterPi, 5.0, kTop, 3.0), 4.9657359028, 1e-9);
  for (double offset : {-1e-6, 1e-6}) {
    const double f = (2.0 + offset) / 1.3;
    EXPECT_NEAR(slice_vertical_stress(1, 1.0, f, kMuWall, kQuarterPi, 5.0, kTop, 3.0), 4.9657359028, 5e-6)
        << "n − 1 = " << offset;
  }
}

TEST(SliceStress, RejectsTheApexAndBadShapes) {
  EXPECT_THROW(slice_vertical_stress(2, 1.0, 1.0, kMuWall, kQuarterPi, 0.0, kTop, 3.0), std::invalid_argument);
  EXPECT_THROW(slice_vertical_stress(3, 1.0, 1.0, kMuWall, kQuarterPi, 5.0, kTop, 3.0), std::invalid_argument);
  EXPECT_THROW(slice_vertical_stress(2, 1.0, 1.0, kMuWall, 0.0, 5.0, kTop, 3.0), std::invalid_argument);
}

TEST(Beverloo, ReproducesThePaperThreeDimensionalPrediction) {
  // PHYSICS §1: 0.58 · 0.53 · (6/π) · (9 − 1.4 · 0.95)^{2.5} = 0.587091 · 7.67^{2.5} = 0.587091 · 162.9253
  // = 95.6519. PHYSICS rounds this to "≈ 95"; it is within 1 of that, not within 0.5.
  const double rate = beverloo_rate(3, 0.58, 0.53 * particle_density(3), 9.0, 1.4, 0.95);
  EXPECT_NEAR(rate, 95.6519109208, 1e-8);
  EXPECT_NEAR(rate, 95.0, 1.0);
}

TEST(Beverloo, TwoDimensionalSlotAndClosedOrifice) {
  // 0.8 · (0.83 · 4/π) · (8 − 1.4)^{1.5} = 0.8 · 1.056789 · 16.955707 = 14.334881.
  EXPECT_NEAR(beverloo_rate(2, 0.8, 0.83 * particle_density(2), 8.0, 1.4, 1.0), 14.3348813064, 1e-8);
  // √g scaling: g = 4 doubles the rate.
  EXPECT_NEAR(beverloo_rate(2, 0.8, 0.83 * particle_density(2), 8.0, 1.4, 1.0, 4.0), 2 * 14.3348813064, 1e-8);
  EXPECT_EQ(beverloo_rate(2, 0.8, 1.0, 1.4, 1.4, 1.0), 0.0);
  EXPECT_EQ(beverloo_rate(3, 0.58, 1.0, 1.0, 1.4, 1.0), 0.0);
}

TEST(RoseTanaka, HopperFactor) {
  // tan 19° = 0.344328, tan 45° = 1: 0.344328^{−0.35} = e^{0.35 · 1.066162} = 1.452312.
  EXPECT_NEAR(rose_tanaka_factor(19.0), 1.452311752, 1e-8);
  EXPECT_NEAR(rose_tanaka_factor(19.0, 45.0), 1.452311752, 1e-8);
  EXPECT_EQ(rose_tanaka_factor(90.0), 1.0);
  EXPECT_EQ(rose_tanaka_factor(50.0), 1.0);
  EXPECT_EQ(rose_tanaka_factor(45.0), 1.0);
  EXPECT_THROW(rose_tanaka_factor(0.0), std::invalid_argument);
}

// PHYSICS §5's worked case: δ = 40°, φ_w = 20° gives α_c = 27.0° (β = 26.07°, ½ arccos 0.2779 =
// 36.93°); a smoother wall allows a wider cone; φ_w beyond δ is clipped to δ.
TEST(Jenike, CriticalHalfAngleOfACone) {
  EXPECT_NEAR(jenike_critical_half_angle(40.0, 20.0), 27.0, 0.05);
  EXPECT_GT(jenike_critical_half_angle(40.0, 10.0), jenike_critical_half_angle(40.0, 20.0));
  EXPECT_DOUBLE_EQ(jenike_critical_half_angle(40.0, 50.0), jenike_critical_half_angle(40.0, 40.0));
  EXPECT_THROW(jenike_critical_half_angle(0.0, 10.0), std::invalid_argument);
}

TEST(ParticleDensity, UnitMassSphereAndDisc) {
  // 6/π = 1.909859 (mass 1 / volume π/6), 4/π = 1.273240 (mass 1 / area π/4 at unit thickness).
  EXPECT_NEAR(particle_density(3), 1.909859317103, 1e-11);
  EXPECT_NEAR(particle_density(2), 1.273239544735, 1e-11);
  EXPECT_THROW(particle_density(1), std::invalid_argument);
}

TEST(OverlapCorrectedFraction, ScalesWithSeparationToTheDimension) {
  // 0.6 · 0.98³ = 0.6 · 0.941192 = 0.5647152; 0.8 · 0.98² = 0.8 · 0.9604 = 0.76832.
  EXPECT_NEAR(overlap_corrected_fraction(3, 0.6, 0.98), 0.5647152, 1e-12);
  EXPECT_NEAR(overlap_corrected_fraction(2, 0.8, 0.98), 0.76832, 1e-12);
}

}  // namespace
}  // namespace hopperdem::theory
