// Whole-engine dynamics against analytic results: restitution, energy conservation, a
// particle at rest, rolling and sliding down an incline (SPEC §3, PHYSICS §4).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "hopperdem/errors.hpp"
#include "hopperdem/sim/simulation.hpp"
#include "scenes.hpp"

namespace hopperdem {
namespace {

// A point at lateral coordinates (x, y) and height h; 2D ignores y.
template <int D>
Vec<D> at(double x, double y, double h) {
  Vec<D> v{};
  v[0] = x;
  if constexpr (D == 3) v[1] = y;
  v[D - 1] = h;
  return v;
}

// Head-on collision of two equal particles, Hooke law with damping ratio ζ = c_n.
// Without the no-attraction clamp the restitution is e = exp(−πζ/√(1 − ζ²)) (PHYSICS §4).
// The clamp ends the contact when the force kx + γẋ reaches zero, before the overlap does:
// at ω_d t* = π − atan(2ζ√(1 − ζ²)/(1 − 2ζ²)), giving
// e = exp(−ζωt*) |cos ω_d t* − ζ/√(1 − ζ²) sin ω_d t*| (Schwager & Pöschel 2007). Both are
// checked: the first for small ζ, where the two agree, the second for any ζ.
double clamped_restitution(double zeta) {
  const double root = std::sqrt(1 - zeta * zeta);
  const double phase = std::numbers::pi - std::atan(2 * zeta * root / (1 - 2 * zeta * zeta));  // ω_d t*
  return std::exp(-zeta * phase / root) * std::abs(std::cos(phase) - zeta / root * std::sin(phase));
}

double head_on_restitution(double zeta, double dt, ContactConventions conventions = {},
                           Precision precision = Precision::full_double) {
  Settings s = scenes::quiet_box(3);
  s.particle_pair.normal_damping = zeta;
  s.conventions = conventions;
  s.precision = precision;
  s.step = dt;
  Simulation<3> sim(s);
  const double speed = 0.5;
  sim.add_particle(at<3>(-0.6, 0, 5), at<3>(speed, 0, 0), Vec3{}, 1.0);
  sim.add_particle(at<3>(0.6, 0, 5), at<3>(-speed, 0, 0), Vec3{}, 1.0);
  sim.run_until(2.0);
  return (sim.particles().velocity[1][0] - sim.particles().velocity[0][0]) / (2 * speed);
}

class Restitution : public ::testing::TestWithParam<double> {};

TEST_P(Restitution, HookeHeadOnMatchesDampingRatio) {
  const double zeta = GetParam();
  const double exact = clamped_restitution(zeta);
  // At the paper's Δt the error (which step the contact starts in, half-step velocities in
  // the dashpot) is about 1 %; it vanishes as Δt → 0.
  const double coarse = head_on_restitution(zeta, 1e-3), fine = head_on_restitution(zeta, 2e-5);
  EXPECT_NEAR(coarse, exact, 0.015 * exact) << "zeta = " << zeta;
  EXPECT_NEAR(fine, exact, 5e-4 * exact) << "zeta = " << zeta;
  if (zeta <= 0.05) {
    const double linear = std::exp(-std::numbers::pi * zeta / std::sqrt(1 - zeta * zeta));
    EXPECT_NEAR(coarse, linear, 0.01 * linear) << "zeta = " << zeta;
  }
}
INSTANTIATE_TEST_SUITE_P(DampingRatios, Restitution, ::testing::Values(0.02, 0.05, 0.1, 0.3, 0.5));

// Conventions: with attraction allowed the contact lasts until the overlap is gone, and e is
// exactly the linear formula; an absolute dashpot γ = c gives ζ = c/(2√(m_eff k)).
TEST(Restitution, WithAttractionFollowsTheLinearFormula) {
  ContactConventions attraction;
  attraction.no_attraction = false;
  for (double zeta : {0.1, 0.3, 0.5}) {
    const double linear = std::exp(-std::numbers::pi * zeta / std::sqrt(1 - zeta * zeta));
    EXPECT_NEAR(head_on_restitution(zeta, 2e-5, attraction), linear, 5e-4 * linear) << "zeta = " << zeta;
  }
}
TEST(Restitution, AbsoluteDampingCoefficient) {
  ContactConventions absolute;
  absolute.damping = DampingModel::absolute;
  const double zeta = 0.3, coefficient = zeta * 2 * std::sqrt(0.5 * 500.0);  // m_eff = 1/2, k = 500
  EXPECT_NEAR(head_on_restitution(coefficient, 2e-5, absolute), clamped_restitution(zeta), 5e-4);
}

// γ per unit mass (LAMMPS's γ_n): γ = c m_eff gives ζ = c √m_eff / (2√k).
TEST(Restitution, MassProportionalDampingCoefficient) {
  ContactConventions per_mass;
  per_mass.damping = DampingModel::mass_proportional;
  const double zeta = 0.3, coefficient = zeta * 2 * std::sqrt(500.0 / 0.5);  // m_eff = 1/2, k = 500
  EXPECT_NEAR(head_on_restitution(coefficient, 2e-5, per_mass), clamped_restitution(zeta), 5e-4);
}

// In mixed precision (the contact in float) the restitution is the same to float's tolerance.
TEST(Restitution, MixedPrecisionMatchesDampingRatio) {
  for (double zeta : {0.05, 0.3, 0.5}) {
    const double exact = clamped_restitution(zeta);
    const double mixed = head_on_restitution(zeta, 2e-5, {}, Precision::mixed);
    EXPECT_NEAR(mixed, exact, 5e-4 * exact) << "zeta = " << zeta;
    EXPECT_NEAR(mixed, head_on_restitution(zeta, 2e-5), 1e-5) << "zeta = " << zeta;
  }
}

TEST(Restitution, UndampedCollisionIsElastic) {
  Settings s = scenes::quiet_box(2);
  Simulation<2> sim(s);
  sim.add_particle(at<2>(-0.6, 0, 5), at<2>(1.0, 0, 0), 0.0, 1.0);
  sim.add_particle(at<2>(0.6, 0, 5), at<2>(-1.0, 0, 0), 0.0, 1.0);
  sim.run_until(1.5);
  // Velocity Verlet's error for a contact that starts between steps is O((ωΔt)²) ≈ 1e-3.
  EXPECT_NEAR(sim.particles().velocity[0][0], -1.0, 5e-4);
  EXPECT_NEAR(sim.particles().velocity[1][0], 1.0, 5e-4);
}

// Without damping or friction the total energy (kinetic + gravitational + elastic) is
// conserved: velocity Verlet has bounded, O(Δt²) energy error and no drift.
template <int D>
void check_energy_conservation(NormalLaw law, Precision precision = Precision::full_double) {
  Settings s = scenes::quiet_box(D, law);
  s.precision = precision;
  s.box = {6.0, 6.0, 40.0};
  s.gravity.assign(D, 0.0);
  s.gravity[D - 1] = -1.0;
  Simulation<D> sim(s);
  std::mt19937_64 random(3);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int layer = 0; layer < 4; ++layer)
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < (D == 3 ? 4 : 1); ++j)
        sim.add_particle(at<D>(-1.8 + 1.2 * i + 0.1 * unit(random), -1.8 + 1.2 * j, 1.0 + 1.3 * layer),
                         at<D>(unit(random), unit(random), unit(random)), Spin<D>{}, 0.9 + 0.1 * (i % 2));
  auto energy = [&] {
    return sim.translational_kinetic_energy() + sim.rotational_kinetic_energy() +
           sim.gravitational_potential_energy() + sim.elastic_energy();
  };
  const double start = energy();
  double largest_error = 0.0;
  for (int block = 0; block < 40; ++block) {
    sim.run_until(sim.time() + 0.5);
    largest_error = std::max(largest_error, std::abs(energy() - start));
  }
  EXPECT_GT(sim.counters().contacts + sim.neighbors().pairs().size(), 0u);
  EXPECT_LT(largest_error, 2e-3 * std::abs(start)) << "start " << start << " end " << energy();
}

TEST(EnergyConservation, Hooke2D) { check_energy_conservation<2>(HookeLaw{500.0}); }
TEST(EnergyConservation, Hooke3D) { check_energy_conservation<3>(HookeLaw{500.0}); }
TEST(EnergyConservation, Hertz3D) { check_energy_conservation<3>(HertzLaw{50000.0}); }
TEST(EnergyConservation, ContinuousInteraction2D) { check_energy_conservation<2>(ContinuousLaw{36.0, 1.2}); }
// In mixed precision: the float contact's rounding adds no drift over the impacts.
TEST(EnergyConservation, MixedPrecisionHooke3D) { check_energy_conservation<3>(HookeLaw{500.0}, Precision::mixed); }
TEST(EnergyConservation, MixedPrecisionHertz3D) { check_energy_conservation<3>(HertzLaw{50000.0}, Precision::mixed); }
TEST(EnergyConservation, MixedPrecisionContinuousInteraction2D) {
  check_energy_conservation<2>(ContinuousLaw{36.0, 1.2}, Precision::mixed);
}

// A particle resting on the floor: the mirror-image overlap δ_n = d − 2h carries its weight,
// so for Hooke δ_n = mg/k (SPEC §4).
TEST(RestingParticle, HookeOverlapCarriesTheWeight) {
  Settings s = scenes::quiet_box(3);
  s.gravity = {0, 0, -1};
  s.wall_pair.normal_damping = 0.5;
  Simulation<3> sim(s);
  sim.add_particle(at<3>(0, 0, 0.5), Vec3{}, Vec3{}, 0.9);
  sim.run_until(20.0);
  const double mass = 0.9 * 0.9 * 0.9;
  const double overlap = 0.9 - 2 * sim.particles().position[0][2];
  EXPECT_NEAR(overlap, mass / 500.0, 1e-9);
  EXPECT_NEAR(sim.particles().velocity[0][2], 0.0, 1e-9);
}

// The plane wall convention: r = h, σ_ij = R, so for Hooke R − h = mg/k.
TEST(RestingParticle, PlaneWallOverlapCarriesTheWeight) {
  Settings s = scenes::quiet_box(2);
  s.gravity = {0, -1};
  s.wall_pair.normal_damping = 0.5;
  s.conventions.wall = WallModel::plane;
  Simulation<2> sim(s);
  sim.add_particle(at<2>(0, 0, 0.46), Vec2{}, 0.0, 0.9);
  sim.run_until(20.0);
  EXPECT_NEAR(0.45 - sim.particles().position[0][1], 0.81 / 500.0, 1e-9);
}

// A particle released on an incline (gravity tilted by θ over a flat floor): it rolls without
// slipping at (5/7) g sin θ (sphere) or (2/3) g sin θ (disc) while tan θ < (7/2) μ_w (sphere)
// or 3 μ_w (disc), and slides at g (sin θ − μ_w cos θ) above that (PHYSICS §4).
template <int D>
double incline_acceleration(double degrees, double wall_friction, LeverArm lever = LeverArm::diameter_ratio,
                            TangentialModel tangential = MindlinTangential{}) {
  Settings s = scenes::quiet_box(D, HookeLaw{2000.0});
  s.tangential = tangential;
  s.box = {400.0, 10.0, 10.0};
  const double theta = degrees * std::numbers::pi / 180.0;
  s.gravity.assign(D, 0.0);
  s.gravity[0] = std::sin(theta);
  s.gravity[D - 1] = -std::cos(theta);
  s.wall_pair = {wall_friction, 0.37, 0.5, 0.5};
  s.conventions.lever_arm = lever;
  Simulation<D> sim(s);
  Vec<D> start{};
  start[0] = -150.0;
  start[D - 1] = 0.5 - 0.5 * std::cos(theta) / 2000.0;  // at its static overlap
  sim.add_particle(start, Vec<D>{}, Spin<D>{}, 1.0);
  sim.run_until(2.0);  // let the start-up transient of the tangential spring die out
  const double v1 = sim.particles().velocity[0][0], t1 = sim.time();
  sim.run_until(8.0);
  return (sim.particles().velocity[0][0] - v1) / (sim.time() - t1);
}

TEST(Incline, SphereRollsAtFiveSevenths) {
  const double theta = 30 * std::numbers::pi / 180;  // tan 30° = 0.58 < 3.5 · 0.3
  EXPECT_NEAR(incline_acceleration<3>(30, 0.3), 5.0 / 7.0 * std::sin(theta), 0.01 * std::sin(theta));
}
TEST(Incline, SphereRollsAtFiveSeventhsWithRadiusLever) {
  const double theta = 30 * std::numbers::pi / 180;
  EXPECT_NEAR(incline_acceleration<3>(30, 0.3, LeverArm::radius), 5.0 / 7.0 * std::sin(theta), 0.01 * std::sin(theta));
}
TEST(Incline, DiscRollsAtTwoThirds) {
  const double theta = 30 * std::numbers::pi / 180;  // tan 30° < 3 · 0.3
  EXPECT_NEAR(incline_acceleration<2>(30, 0.3), 2.0 / 3.0 * std::sin(theta), 0.01 * std::sin(theta));
}
TEST(Incline, SphereSlidesAboveTheThreshold) {
  const double theta = 50 * std::numbers::pi / 180;  // tan 50° = 1.19 > 1.05
  const double sliding = std::sin(theta) - 0.3 * std::cos(theta);
  EXPECT_NEAR(incline_acceleration<3>(50, 0.3), sliding, 0.01 * sliding);
}
TEST(Incline, DiscSlidesAboveTheThreshold) {
  const double theta = 45 * std::numbers::pi / 180;  // tan 45° = 1 > 0.9
  const double sliding = std::sin(theta) - 0.3 * std::cos(theta);
  EXPECT_NEAR(incline_acceleration<2>(45, 0.3), sliding, 0.01 * sliding);
}
TEST(Incline, SphereJustBelowTheThresholdStillRolls) {
  const double theta = std::atan(3.5 * 0.3) - 0.05;
  EXPECT_NEAR(incline_acceleration<3>(theta * 180 / std::numbers::pi, 0.3), 5.0 / 7.0 * std::sin(theta),
              0.01 * std::sin(theta));
}

// The linear tangential spring (contact.tangential = "linear") obeys the same rigid-body
// limits: rolling at 5/7 g sin θ below tan θ = 7/2 μ_w, sliding at g (sin θ − μ_w cos θ) above.
TEST(Incline, SphereRollsAtFiveSeventhsLinearSpring) {
  const double theta = 30 * std::numbers::pi / 180;
  EXPECT_NEAR(incline_acceleration<3>(30, 0.3, LeverArm::diameter_ratio, LinearTangential{}),
              5.0 / 7.0 * std::sin(theta), 0.01 * std::sin(theta));
}
TEST(Incline, SphereJustBelowTheThresholdRollsLinearSpring) {
  const double theta = std::atan(3.5 * 0.3) - 0.05;
  EXPECT_NEAR(incline_acceleration<3>(theta * 180 / std::numbers::pi, 0.3, LeverArm::radius, LinearTangential{}),
              5.0 / 7.0 * std::sin(theta), 0.01 * std::sin(theta));
}
TEST(Incline, SphereSlidesAboveTheThresholdLinearSpring) {
  const double theta = 50 * std::numbers::pi / 180;
  const double sliding = std::sin(theta) - 0.3 * std::cos(theta);
  EXPECT_NEAR(incline_acceleration<3>(50, 0.3, LeverArm::diameter_ratio, LinearTangential{}), sliding,
              0.01 * sliding);
}
TEST(Incline, DiscRollsAtTwoThirdsLinearSpring) {
  const double theta = 30 * std::numbers::pi / 180;
  EXPECT_NEAR(incline_acceleration<2>(30, 0.3, LeverArm::diameter_ratio, LinearTangential{}),
              2.0 / 3.0 * std::sin(theta), 0.01 * std::sin(theta));
}

TEST(RunHealth, BlowUpStopsWithADiagnosis) {
  Settings s = scenes::quiet_box(3);
  s.step = 0.2;  // far beyond the Hooke limit: the collision explodes
  Simulation<3> sim(s);
  sim.add_particle(at<3>(-0.6, 0, 5), at<3>(1, 0, 0), Vec3{}, 1.0);
  sim.add_particle(at<3>(0.6, 0, 5), at<3>(-1, 0, 0), Vec3{}, 1.0);
  try {
    sim.run_until(50.0);
    FAIL() << "expected a SimulationError";
  } catch (const SimulationError& e) {
    EXPECT_NE(std::string(e.what()).find("time step"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hopperdem
