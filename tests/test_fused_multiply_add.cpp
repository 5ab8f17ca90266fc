// The tangential force built with fused multiply-adds (-mfma -ffp-contract=fast), as
// -march=native and aarch64 builds are. There 1 − δ_max·(1/δ_max) rounds below zero for some
// δ_max: its square root was NaN, and the first contact to slide blew the run up.
#include <gtest/gtest.h>

#include <cmath>

#include "hopperdem/contact/contact_force.hpp"

namespace hopperdem {
namespace {

TEST(FusedMultiplyAdd, GrossSlidingForceIsFiniteAndAmontons) {
  const MaterialPair material{0.6, 0.73, 0.5, 0.5};
  for (int k = 1; k <= 2000; ++k) {
    const double overlap = 1e-4 * k;
    Vec3 displacement{{1.0, 0.0, 0.0}};  // far beyond δ_max: gross sliding
    ContactCounters counters;
    const Vec3 force = mindlin_tangential_force(displacement, Vec3{{0, 0, 1}}, Vec3{}, 5.0, 5.0, overlap, 1.0,
                                                material, 1e-3, counters);
    ASSERT_TRUE(std::isfinite(force[0])) << "overlap " << overlap;
    ASSERT_NEAR(norm(force), 0.6 * 5.0, 1e-9) << "overlap " << overlap;
  }
}

}  // namespace
}  // namespace hopperdem
