// The Mindlin-type tangential force with memory (SPEC §3.3) against its formula.
#include <gtest/gtest.h>

#include <cmath>

#include "hopperdem/contact/contact_force.hpp"

namespace hopperdem {
namespace {

constexpr double kDt = 1e-3;

// Drives a contact tangentially at constant speed with no damping and compares the force with
// F_T = μ F_N [1 − (1 − |δ_t|/δ_max)^{3/2}] up to gross sliding, then μ F_N.
TEST(MindlinFriction, FollowsTheMindlinCurveUpToGrossSliding) {
  const MaterialPair material{0.6, 0.73, 0.0, 0.0};
  const double elastic = 5.0, overlap = 0.05, limit = 0.73 * overlap;
  const Vec3 normal{{0, 0, 1}}, velocity{{0.5, 0, 0}};
  Vec3 displacement{};
  ContactCounters counters;
  for (int step = 1; step <= 200; ++step) {
    const Vec3 force = mindlin_tangential_force(displacement, normal, velocity, elastic, elastic, overlap, 1.0,
                                                material, kDt, counters);
    const double travelled = std::min(step * 0.5 * kDt, limit);
    const double expected = 0.6 * elastic * (1 - std::pow(1 - travelled / limit, 1.5));
    ASSERT_NEAR(norm(displacement), travelled, 1e-12) << "step " << step;
    ASSERT_NEAR(force[0], -expected, 1e-9) << "step " << step;  // opposes δ_t
    ASSERT_NEAR(force[1], 0.0, 1e-15);
  }
  EXPECT_GT(counters.sliding, 0u);
  EXPECT_NEAR(norm(displacement), limit, 1e-12);  // gross sliding clips |δ_t| to δ_max
}

TEST(MindlinFriction, GrossSlidingForceIsAmontons) {
  const MaterialPair material{0.3, 0.37, 0.0, 0.0};
  Vec2 displacement{{1.0, 0.0}};  // far beyond δ_max
  ContactCounters counters;
  const Vec2 force = mindlin_tangential_force(displacement, Vec2{{0, 1}}, Vec2{}, 2.0, 2.0, 0.1, 1.0, material, kDt,
                                              counters);
  EXPECT_NEAR(norm(force), 0.3 * 2.0, 1e-12);
  EXPECT_NEAR(displacement[0], 0.037, 1e-12);
  EXPECT_EQ(counters.sliding, 1u);
}

TEST(MindlinFriction, ProjectionOntoTheNewTangentPlaneKeepsTheMagnitude) {
  const MaterialPair material{0.6, 10.0, 0.0, 0.0};  // δ_max large: no sliding
  Vec3 displacement{{0.01, 0.0, 0.0}};
  const double angle = 0.3;
  const Vec3 normal{{std::sin(angle), 0.0, std::cos(angle)}};  // the contact normal has rotated
  ContactCounters counters;
  mindlin_tangential_force(displacement, normal, Vec3{}, 1.0, 1.0, 0.1, 1.0, material, kDt, counters);
  EXPECT_NEAR(norm(displacement), 0.01, 1e-15);
  EXPECT_NEAR(dot(displacement, normal), 0.0, 1e-15);
  EXPECT_GT(displacement[0], 0.0);  // keeps its sense
}

TEST(MindlinFriction, DampingAndCoulombCapOnTheTotal) {
  // c_t > 0 adds −γ_t v_t with γ_t = 2 c_t √(m_eff k_T0), k_T0 = 3 μ F_N/(2 δ_max); the total
  // is capped at μ F_n.
  const MaterialPair material{0.5, 0.5, 0.0, 0.2};
  const double elastic = 1.0, overlap = 0.1, mass = 0.5;
  Vec2 displacement{};
  ContactCounters counters;
  const Vec2 velocity{{0.01, 0}};
  const Vec2 force = mindlin_tangential_force(displacement, Vec2{{0, 1}}, velocity, elastic, elastic, overlap, mass,
                                              material, kDt, counters);
  const double limit = 0.05, k0 = 1.5 * 0.5 * elastic / limit;
  const double elastic_part = 0.5 * elastic * (1 - std::pow(1 - 1e-5 / limit, 1.5));
  EXPECT_NEAR(force[0], -elastic_part - 2 * 0.2 * std::sqrt(mass * k0) * 0.01, 1e-12);
  // A fast slip is capped at μ F_n.
  Vec2 d2{};
  const Vec2 capped = mindlin_tangential_force(d2, Vec2{{0, 1}}, Vec2{{100.0, 0}}, elastic, elastic, overlap, mass,
                                               material, kDt, counters);
  EXPECT_NEAR(norm(capped), 0.5 * elastic, 1e-12);
}

TEST(MindlinFriction, CoulombCapOnTheElasticPartConvention) {
  const MaterialPair material{0.5, 0.5, 0.0, 0.2};
  ContactConventions elastic_cap;
  elastic_cap.coulomb_cap = CoulombCap::elastic;
  ContactCounters counters;
  Vec2 a{}, b{};
  // Total normal force 3 (damped), elastic 1: the cap is μ·3 by default, μ·1 with the convention.
  const Vec2 fast{{100.0, 0}};
  EXPECT_NEAR(norm(mindlin_tangential_force(a, Vec2{{0, 1}}, fast, 1.0, 3.0, 0.1, 0.5, material, kDt, counters)), 1.5,
              1e-12);
  EXPECT_NEAR(norm(mindlin_tangential_force(b, Vec2{{0, 1}}, fast, 1.0, 3.0, 0.1, 0.5, material, kDt, counters,
                                            elastic_cap)),
              0.5, 1e-12);
}

TEST(MindlinFriction, NoFrictionWithoutOverlapOrWithoutMu) {
  ContactCounters counters;
  Vec3 displacement{{0.01, 0, 0}};
  const Vec3 f = mindlin_tangential_force(displacement, Vec3{{0, 0, 1}}, Vec3{{1, 0, 0}}, 1.0, 1.0, 0.0, 1.0,
                                          MaterialPair{0.6, 0.73, 0.5, 0.5}, kDt, counters);
  EXPECT_EQ(norm2(f), 0.0);
  EXPECT_EQ(norm2(displacement), 0.0);  // δ_max = 0: nothing to remember
  Vec3 d2{};
  const Vec3 g = mindlin_tangential_force(d2, Vec3{{0, 0, 1}}, Vec3{{1, 0, 0}}, 1.0, 1.0, 0.1, 1.0,
                                          MaterialPair{0.0, 0.73, 0.5, 0.5}, kDt, counters);
  EXPECT_EQ(norm2(g), 0.0);
}

}  // namespace
}  // namespace hopperdem
