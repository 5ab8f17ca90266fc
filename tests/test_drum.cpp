// A rotating drum's dynamic angle of repose (measure/drum.*): synthetic beds below a plane of
// known angle, leaning with the rotation and against it, and curling at the wall; the Froude
// number, also of a spin set from the command line; the samples' times, statistics and
// checkpointed state; and a short drum run whose bed leans the way it turns, resumed alike.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <numbers>

#include "hopperdem/measure/drum.hpp"
#include "hopperdem/session/run.hpp"
#include "hopperdem/session/scenario.hpp"
#include "test_files.hpp"

namespace hopperdem {
namespace {

namespace fs = std::filesystem;

constexpr double kRadius = 10.0, kGrainDiameter = 1.0;

using hopperdem::test_support::tangent;

// A bed filling a drum of kRadius (its axis along y at height kRadius) below the plane
// z = base + slope x: columns of touching spheres every 0.3 σ in x (not a divisor of the bins)
// and every σ in y, each from the wall up to a top on the plane.
Particles<3> bed(double base, double slope) {
  Particles<3> p;
  for (int k = -33; k <= 33; ++k) {
    const double x = 0.3 * k, reach = kRadius - 0.5 * kGrainDiameter;
    if (std::abs(x) >= reach) continue;
    const double floor = kRadius - std::sqrt(reach * reach - x * x);  // the lowest centre inside the wall
    for (double centre = base + slope * x - 0.5 * kGrainDiameter; centre >= floor; centre -= kGrainDiameter)
      for (double y = -2.0; y <= 2.0; y += kGrainDiameter) p.add(p.size(), Vec3{{x, y, centre}}, Vec3{}, Vec3{}, kGrainDiameter);
  }
  return p;
}

// The share of the drum's cross-section below z = base + slope x, summed in thin strips.
double fraction_below(double base, double slope) {
  const int strips = 200000;
  double area = 0;
  for (int i = 0; i < strips; ++i) {
    const double x = -kRadius + (i + 0.5) * 2.0 * kRadius / strips, half = std::sqrt(kRadius * kRadius - x * x);
    area += std::clamp(base + slope * x - (kRadius - half), 0.0, 2.0 * half) * 2.0 * kRadius / strips;
  }
  return area / (std::numbers::pi * kRadius * kRadius);
}

// A turn about +y carries the bed up the −x side: a bed leaning with it rises towards −x.
TEST(Drum, ABedLeaningWithTheRotationGivesItsAngle) {
  const double slope = -tangent(30.0);
  const DrumSurface s = measure_drum_surface(bed(kRadius, slope), kRadius, 0.1, kGrainDiameter);
  ASSERT_TRUE(s.angle && s.slope && s.fill_fraction);
  EXPECT_NEAR(*s.angle, 30.0, 1.0);
  EXPECT_NEAR(*s.slope, slope, tangent(31.0) - tangent(30.0));
  EXPECT_NEAR(*s.fill_fraction, fraction_below(kRadius, slope), 0.02);
  EXPECT_NEAR(*s.fill_fraction, 0.5, 0.02);  // through the axis: half full
  // The surface's bins span the bed: up to the wall on the high side (where it curls along the
  // wall), to where the plane meets the wall, at R cos 30°, on the low; the fit their middle
  // 60 %, a bin per σ.
  EXPECT_NEAR(s.chord_low, -kRadius, 1.0);
  EXPECT_NEAR(s.chord_high, kRadius * std::cos(std::numbers::pi / 6), 1.0);
  EXPECT_NEAR(s.fit_high - s.fit_low, kDrumFitFraction * (s.chord_high - s.chord_low), 1e-9);
  EXPECT_NEAR(static_cast<double>(s.points), s.fit_high - s.fit_low, 1.0);
  EXPECT_EQ(s.particles, bed(kRadius, slope).size());
}

// Where the surface curls against the wall (the rising wall drags grains above the slope, up to
// 3σ here within 2.5σ of it), the fit, kept to the middle of the chord, still gives the slope.
TEST(Drum, TheSurfaceCurlingAtTheWallIsLeftOutOfTheFit) {
  const double slope = -tangent(30.0);
  Particles<3> p = bed(kRadius, slope);
  for (double x = -kRadius + 0.6; x < -kRadius + 2.5; x += 0.3)
    for (double lift = 0.5; lift < 3.0; lift += kGrainDiameter)
      p.add(p.size(), Vec3{{x, 0.0, kRadius + slope * x + lift}}, Vec3{}, Vec3{}, kGrainDiameter);
  const DrumSurface s = measure_drum_surface(p, kRadius, 0.1, kGrainDiameter);
  ASSERT_TRUE(s.angle);
  EXPECT_NEAR(*s.angle, 30.0, 1.0);
  EXPECT_GT(s.fit_low, -kRadius + 2.5);
}

// A bed leaning against the rotation (rising towards +x under a turn about +y), lower in the
// drum: a negative angle, and a fill below a half. Turned the other way, the same bed leans with it.
TEST(Drum, ABedLeaningAgainstTheRotationGivesANegativeAngle) {
  const double slope = tangent(25.0), base = 0.8 * kRadius;
  const Particles<3> p = bed(base, slope);
  const DrumSurface s = measure_drum_surface(p, kRadius, 0.1, kGrainDiameter);
  ASSERT_TRUE(s.angle && s.fill_fraction);
  EXPECT_NEAR(*s.angle, -25.0, 1.0);
  EXPECT_NEAR(*s.fill_fraction, fraction_below(base, slope), 0.02);
  EXPECT_LT(*s.fill_fraction, 0.45);
  const DrumSurface reversed = measure_drum_surface(p, kRadius, -0.1, kGrainDiameter);
  ASSERT_TRUE(reversed.angle);
  EXPECT_NEAR(*reversed.angle, 25.0, 1.0);
  // The fit keeps to the middle of the bed's chord, which the wall shortens on the low side.
  EXPECT_NEAR(0.5 * (s.fit_low + s.fit_high), 0.5 * (s.chord_low + s.chord_high), 1e-9);
}

// No particle: no surface, no angle, and nothing that is not a number.
TEST(Drum, AnEmptyDrumHasNoAngle) {
  const DrumSurface s = measure_drum_surface(Particles<3>{}, kRadius, 0.1, kGrainDiameter);
  EXPECT_FALSE(s.angle || s.slope || s.fill_fraction);
  EXPECT_EQ(s.points, 0u);
  EXPECT_TRUE(s.x.empty());
}

Settings drum_settings(double omega) {
  Settings s;
  s.container = ContainerKind::mesh;
  s.mesh_shape.kind = BuiltinShape::drum;
  s.hopper.diameter = 2.0 * kRadius;
  WallMotion turn;
  turn.kind = MotionKind::rotation;
  turn.axis = Vec3{{0, 1, 0}};
  turn.centre = Vec3{{0, 0, kRadius}};
  turn.angular_velocity = omega;
  turn.start = 3.0;
  turn.ramp = 2.0;
  s.wall_motions = {{"drum", turn}};
  return s;
}

// Fr = ω² R / |g|, the drum's radius from hopper.diameter, |g| from the gravity vector (1 when
// unset); a turn about −y is a negative ω about +y.
TEST(Drum, TheFroudeNumberIsOmegaSquaredRadiusOverG) {
  EXPECT_DOUBLE_EQ(froude_number(0.1, 10.0, 1.0), 0.1);
  EXPECT_DOUBLE_EQ(froude_number(-0.2, 5.0, 2.0), 0.1);
  Settings s = drum_settings(0.1);
  auto r = drum_rotation(s);
  ASSERT_TRUE(r);
  EXPECT_DOUBLE_EQ(r->radius, kRadius);
  EXPECT_DOUBLE_EQ(r->angular_velocity, 0.1);
  EXPECT_DOUBLE_EQ(r->full_speed, 5.0);
  EXPECT_NEAR(r->froude, 0.1, 1e-15);
  s.gravity = {0.0, 0.0, -2.0};
  s.wall_motions[0].motion.axis = Vec3{{0, -1, 0}};
  r = drum_rotation(s);
  ASSERT_TRUE(r);
  EXPECT_DOUBLE_EQ(r->angular_velocity, -0.1);
  EXPECT_NEAR(r->froude, 0.05, 1e-15);
  // Only a drum whose side turns is measured.
  s.wall_motions[0].wall = "ends";
  EXPECT_FALSE(drum_rotation(s));
  Settings cone = drum_settings(0.1);
  cone.mesh_shape.kind = BuiltinShape::cone;
  EXPECT_FALSE(drum_rotation(cone));
}

// Samples are due every drum_interval turns from drum_settle turns after the ramp's end; the
// summary holds their mean and sample standard deviation, and the saved state gives it back.
TEST(Drum, SamplesAreTimedInTurnsAndSurviveTheirState) {
  Settings s = drum_settings(0.1);
  s.drum_settle = 0.25;
  s.drum_interval = 0.01;
  s.step = 0.001;
  DrumAngle drum(s, *drum_rotation(s));
  const double turn = 2.0 * std::numbers::pi / 0.1, first = 5.0 + 0.25 * turn;
  EXPECT_FALSE(drum.due(first - 0.01));
  EXPECT_TRUE(drum.due(first));
  const DrumAngle::json before = drum.summary(first - 1.0);
  EXPECT_EQ(before["samples"], 0u);
  EXPECT_TRUE(before["angle_mean"].is_null());
  ASSERT_EQ(before["warnings"].size(), 1u);
  EXPECT_NE(before["warnings"][0].get<std::string>().find("raise time.stop"), std::string::npos);
  drum.sample(bed(kRadius, -tangent(30.0)), first);
  EXPECT_FALSE(drum.due(first + 0.5 * 0.01 * turn));
  EXPECT_TRUE(drum.due(first + 0.01 * turn));
  drum.sample(bed(kRadius, -tangent(34.0)), first + 0.01 * turn);
  const DrumAngle::json summary = drum.summary(100.0);
  EXPECT_EQ(summary["samples"], 2u);
  const double a = summary["angles"][0].get<double>(), b = summary["angles"][1].get<double>();
  EXPECT_NEAR(a, 30.0, 1.0);
  EXPECT_NEAR(b, 34.0, 1.0);
  EXPECT_NEAR(summary["angle_mean"].get<double>(), 0.5 * (a + b), 1e-12);
  EXPECT_NEAR(summary["angle_sd"].get<double>(), std::abs(a - b) / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(summary["froude"].get<double>(), 0.1, 1e-15);
  EXPECT_NEAR(summary["first_sample"].get<double>(), first, 1e-12);
  EXPECT_TRUE(summary["last"].contains("x"));  // the last sample's surface, for the picture
  EXPECT_TRUE(summary["warnings"].empty());
  DrumAngle restored(s, *drum_rotation(s));
  restored.restore(drum.state());
  EXPECT_EQ(restored.summary(100.0).dump(), summary.dump());
  EXPECT_TRUE(restored.due(first + 0.02 * turn));
  EXPECT_FALSE(restored.due(first + 0.015 * turn));
}

std::string drum_scenario() { return test_support::read_file(fs::path(HOPPERDEM_EXAMPLES) / "drum" / "drum-3d.toml"); }

// A sweep over the drum's spin (--vary mesh.motions.drum.angular_velocity) measures each run at
// its own Froude number: the drum turned the other way, faster, with a shorter ramp.
TEST(Drum, TheFroudeNumberFollowsTheSpinSetFromTheCommandLine) {
  const io::Scenario scenario = io::parse_scenario(drum_scenario(), "drum-3d.toml",
                                                   {"mesh.motions.drum.angular_velocity=-0.25", "mesh.motions.drum.ramp=1",
                                                    "time.step=0.0008"});  // the wall's speed raises the impacts
  const auto r = drum_rotation(scenario.settings);
  ASSERT_TRUE(r);
  EXPECT_DOUBLE_EQ(r->angular_velocity, -0.25);
  EXPECT_NEAR(r->froude, 0.0625 * kRadius, 1e-12);
  EXPECT_DOUBLE_EQ(r->full_speed, 4.0);  // the file's start, 3, and the ramp set
}

// The example drum, turned at Fr = 0.4 (ω = 0.2) and sampled from 0.15 turns after full speed
// (t = 9.7, then every 0.31): the bed leans the way the drum carries it, at an angle a granular
// bed can hold in motion.
// Interrupted between samples and resumed, it gives the same samples.
TEST(Drum, ATurningBedLeansWithTheRotation) {
  const fs::path dir = test_support::own_test_directory();
  fs::remove_all(dir);
  const io::Scenario scenario =
      io::parse_scenario(drum_scenario(), "drum-3d.toml",
                         {"mesh.motions.drum.angular_velocity=0.2", "measure.drum_settle=0.15", "time.stop=14",
                          "time.open=13", "time.step=0.0009", "output.snapshot_interval=0",
                          "simulation.threads=1"});
  RunOptions options;
  options.output_directory = dir / "straight";
  options.progress = false;
  const auto summary = run_scenario(scenario, options);
  ASSERT_TRUE(summary.contains("drum"));
  const auto& d = summary["drum"];
  EXPECT_NEAR(d["froude"].get<double>(), 0.4, 1e-12);
  EXPECT_GE(d["samples"].get<std::size_t>(), 5u) << d.dump();
  EXPECT_TRUE(d["warnings"].empty()) << d["warnings"].dump();
  for (const auto& angle : d["angles"]) {
    EXPECT_GT(angle.get<double>(), 10.0);
    EXPECT_LT(angle.get<double>(), 60.0);
  }
  // 600 spheres of 0.95σ on average, packed at about 0.6: a quarter of the drum's 1885 σ³, and more
  // under a rough surface.
  EXPECT_GT(d["fill_fraction"].get<double>(), 0.2);
  EXPECT_LT(d["fill_fraction"].get<double>(), 0.35);
  options.output_directory = dir / "resumed";
  const auto steps = static_cast<std::uint64_t>(std::llround(12.5 / scenario.settings.step));  // between samples
  options.interrupted = [steps, count = std::uint64_t{0}]() mutable { return ++count >= steps; };
  ASSERT_EQ(run_scenario(scenario, options)["status"], "interrupted");
  options.interrupted = nullptr;
  ASSERT_EQ(resume_run(options)["status"], "finished");
  test_support::expect_same_run_outputs(dir / "straight", dir / "resumed", true);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace hopperdem
