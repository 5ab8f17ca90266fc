// The angle of repose (measure/repose.*) against analytic heaps: columns of particles whose tops
// lie on a surface of known slope, in 2D (left and right flanks, each its own angle) and as a 3D
// cone; a heap wider than its box reported as against the walls; an empty box and a flat bed
// with no angle and no NaN.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "hopperdem/measure/repose.hpp"
#include "test_files.hpp"

namespace hopperdem {
namespace {

constexpr double kDiameter = 1.0;

using hopperdem::test_support::tangent;

// A column of touching particles from the floor up to a top at `top`.
template <int D>
void add_column(Particles<D>& p, const Vec<D>& foot, double top) {
  for (double centre = top - 0.5 * kDiameter; centre > 0.0; centre -= kDiameter) {
    Vec<D> x = foot;
    x[D - 1] = centre;
    p.add(p.size(), x, Vec<D>{}, Spin<D>{}, kDiameter);
  }
}

// The top of a heap of `height` at `angle` degrees at `r` from its axis, as a poured heap's:
// a flat cap at 90 % of the height (the feed's impact) and a single layer of grains rolled out
// over the floor beyond its foot, to 1.5 times its radius (0: no particle there).
double heap_top(double r, double height, double angle) {
  const double foot = height / tangent(angle);
  const double line = std::min(0.9 * height, height - r * tangent(angle));
  return line >= kDiameter ? line : r < 1.5 * foot ? kDiameter : 0.0;
}

// A 2D heap over x = 0, its flanks at `left` and `right` degrees: columns every 0.3 σ from
// x = 0 (not a divisor of the bins, so a bin holds three or four of them).
Particles<2> heap_2d(double height, double left, double right) {
  Particles<2> p;
  for (int k = -600; k <= 600; ++k) {
    const double x = 0.3 * k;
    const double top = heap_top(std::abs(x), height, x < 0 ? left : right);
    if (top > 0) add_column<2>(p, Vec2{{x, 0.0}}, top);
  }
  return p;
}

// A 3D cone at `angle` degrees, columns on a 0.4 σ grid about the axis.
Particles<3> cone(double height, double angle) {
  Particles<3> p;
  for (int i = -150; i <= 150; ++i)
    for (int j = -150; j <= 150; ++j) {
      const double x = 0.4 * i, y = 0.4 * j;
      const double top = heap_top(std::hypot(x, y), height, angle);
      if (top > 0) add_column<3>(p, Vec3{{x, y, 0.0}}, top);
    }
  return p;
}

const BoxShape kWideBox{200.0, 200.0, 60.0};

class Heap2D : public ::testing::TestWithParam<double> {};

// A symmetric heap at 25° and at 35°: both flanks within 1° of it, free-standing.
TEST_P(Heap2D, BothFlanksGiveTheAngle) {
  const double angle = GetParam();
  const Repose r = measure_repose(heap_2d(30.0, angle, angle), kWideBox, kDiameter, 0.5);
  ASSERT_EQ(r.flanks.size(), 2u);
  ASSERT_TRUE(r.left && r.right && r.mean && r.spread);
  EXPECT_NEAR(*r.left, angle, 1.0);
  EXPECT_NEAR(*r.right, angle, 1.0);
  EXPECT_NEAR(*r.mean, angle, 1.0);
  EXPECT_LT(*r.spread, 1.0);
  EXPECT_NEAR(r.heap_height, 27.0, 1e-9);  // the cap
  EXPECT_NEAR(r.fit_low, 0.2 * 27.0, 1e-9);
  EXPECT_NEAR(r.fit_high, 0.8 * 27.0, 1e-9);
  // The fit range, 60 % of the height, spans 16.2/tan(angle) σ of the flank: a point per bin.
  for (const ReposeFlank& f : r.flanks) {
    EXPECT_NEAR(static_cast<double>(f.points), 16.2 / tangent(angle), 2.0) << f.name;
    ASSERT_TRUE(f.toe);
    EXPECT_NEAR(*f.toe, 30.0 / tangent(angle), 2.0) << f.name;  // the line meets the floor at the heap's foot
  }
  EXPECT_TRUE(r.free_standing);
  EXPECT_TRUE(r.warnings.empty()) << r.warnings.front();
  EXPECT_EQ(r.moving, 0u);
}

INSTANTIATE_TEST_SUITE_P(Angles, Heap2D, ::testing::Values(25.0, 35.0));

// Left and right are told apart: a heap at 25° on the left and 35° on the right.
TEST(Repose, LeftAndRightFlanksAreMeasuredApart) {
  const Repose r = measure_repose(heap_2d(30.0, 25.0, 35.0), kWideBox, kDiameter, 0.5);
  ASSERT_TRUE(r.left && r.right && r.mean && r.spread);
  EXPECT_NEAR(*r.left, 25.0, 1.0);
  EXPECT_NEAR(*r.right, 35.0, 1.0);
  EXPECT_NEAR(*r.mean, 30.0, 1.0);
  EXPECT_NEAR(*r.spread, 10.0 / std::sqrt(2.0), 1.0);  // the sample standard deviation of two
  EXPECT_EQ(r.flanks[0].name, "right");
  EXPECT_EQ(r.flanks[1].name, "left");
}

class Cone3D : public ::testing::TestWithParam<double> {};

// A cone at 25° and at 35°: every one of the eight sectors within 1°.
TEST_P(Cone3D, EverySectorGivesTheAngle) {
  const double angle = GetParam();
  const Repose r = measure_repose(cone(16.0, angle), BoxShape{120.0, 120.0, 40.0}, kDiameter, 0.5);
  ASSERT_EQ(r.flanks.size(), 8u);
  for (const ReposeFlank& f : r.flanks) {
    ASSERT_TRUE(f.angle) << f.name;
    EXPECT_NEAR(*f.angle, angle, 1.0) << f.name;
    EXPECT_GE(f.points, 10u) << f.name;
    EXPECT_TRUE(f.free_standing) << f.name;
  }
  EXPECT_EQ(r.flanks[0].name, "right");
  EXPECT_EQ(r.flanks[4].name, "left");
  EXPECT_EQ(r.flanks[2].name, "sector_90");
  ASSERT_TRUE(r.left && r.right && r.mean && r.spread);
  EXPECT_NEAR(*r.mean, angle, 1.0);
  EXPECT_LT(*r.spread, 1.0);
  EXPECT_TRUE(r.free_standing);
}

INSTANTIATE_TEST_SUITE_P(Angles, Cone3D, ::testing::Values(25.0, 35.0));

// The same 25° heap in a box narrower than its foot (at 30/tan 25° = 64 σ from the axis, the
// walls at 40): it leans on both walls, and says so.
TEST(Repose, HeapAgainstTheWallsIsNotFreeStanding) {
  const Particles<2> heap = heap_2d(30.0, 25.0, 25.0);
  Particles<2> p;
  for (std::size_t i = 0; i < heap.size(); ++i)
    if (std::abs(heap.position[i][0]) < 39.5) p.add(p.size(), heap.position[i], Vec2{}, 0.0, kDiameter);
  const Repose r = measure_repose(p, BoxShape{80.0, 80.0, 60.0}, kDiameter, 0.5);
  EXPECT_FALSE(r.free_standing);
  for (const ReposeFlank& f : r.flanks) {
    EXPECT_FALSE(f.free_standing) << f.name;
    EXPECT_GT(f.height_at_wall, r.fit_low) << f.name;
    ASSERT_TRUE(f.toe);
    EXPECT_GT(*f.toe, f.wall_distance) << f.name;
  }
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_NE(r.warnings.front().find("wall"), std::string::npos) << r.warnings.front();
  // The flanks are still measured, and flagged: a number with its warning, not a silent one.
  ASSERT_TRUE(r.mean);
  EXPECT_NEAR(*r.mean, 25.0, 1.0);
}

// No particle: no heap, no angle, and nothing that is not a number.
TEST(Repose, EmptyBoxHasNoAngleAndNoNaN) {
  const Repose r = measure_repose(Particles<3>{}, kWideBox, kDiameter, 0.5);
  EXPECT_FALSE(r.mean || r.spread || r.left || r.right);
  EXPECT_FALSE(r.free_standing);
  EXPECT_EQ(r.heap_height, 0.0);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("no particle at rest"), std::string::npos);
  const auto block = repose_json(r, 5.0);
  EXPECT_TRUE(block["angle_mean"].is_null());
  EXPECT_TRUE(block["angle_spread"].is_null());
  EXPECT_EQ(block["free_standing"], false);
  EXPECT_EQ(block.dump().find("NaN"), std::string::npos);
}

// A level bed across the whole floor (a box filled without a feed): no slope to fit.
TEST(Repose, FlatBedHasNoAngle) {
  Particles<2> p;
  for (double x = -39.5; x <= 39.5; x += 1.0) add_column<2>(p, Vec2{{x, 0.0}}, 10.0 + 0.1 * std::sin(x));
  const Repose r = measure_repose(p, BoxShape{80.0, 80.0, 30.0}, kDiameter, 0.5);
  EXPECT_FALSE(r.mean || r.spread || r.left || r.right);
  EXPECT_FALSE(r.free_standing);
  for (const ReposeFlank& f : r.flanks) {
    EXPECT_EQ(f.points, 0u);
    EXPECT_EQ(f.distance.size(), 40u);  // the surface is there, with no bin in the fit range
  }
  const auto block = repose_json(r, 5.0);
  EXPECT_TRUE(block["flanks"][0]["angle"].is_null());
  EXPECT_EQ(block.dump().find("NaN"), std::string::npos);
}

// Particles still falling onto the heap are left out of the surface, with a warning.
TEST(Repose, MovingParticlesAreLeftOutAndWarned) {
  Particles<2> p = heap_2d(30.0, 30.0, 30.0);
  const std::size_t at_rest = p.size();
  p.add(p.size(), Vec2{{0.0, 50.0}}, Vec2{{0.0, -3.0}}, 0.0, kDiameter);  // falling from the feed
  const Repose r = measure_repose(p, kWideBox, kDiameter, 0.5);
  EXPECT_EQ(r.particles, at_rest);
  EXPECT_EQ(r.moving, 1u);
  EXPECT_NEAR(r.heap_height, 27.0, 1e-9);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("still being poured"), std::string::npos);
  ASSERT_TRUE(r.mean);
  EXPECT_NEAR(*r.mean, 30.0, 1.0);
}

// The repose block belongs to a box poured from a central feed, and to nothing else.
TEST(Repose, OnlyABoxPouredFromAFeedIsAHeap) {
  Settings s;
  s.container = ContainerKind::box;
  s.fill.feed_width = 4.0;
  EXPECT_TRUE(pours_heap(s));
  s.fill.feed_width = 0.0;
  EXPECT_FALSE(pours_heap(s));
  s.container = ContainerKind::hopper;
  s.fill.feed_width = 4.0;
  EXPECT_FALSE(pours_heap(s));
}

}  // namespace
}  // namespace hopperdem
