// The linear tangential spring with a Coulomb cap (contact.tangential = "linear") against
// analytic results: the force of a contact driven tangentially through stick and slip, the
// tangential restitution of an undamped sticking impact, and no energy gained at grazing
// impacts, particle–particle and particle–wall.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "hopperdem/contact/contact_force.hpp"
#include "hopperdem/sim/simulation.hpp"
#include "scenes.hpp"

namespace hopperdem {
namespace {

constexpr double kStep = 1e-3;

// Driven at constant tangential speed v: F_t = −k_t v t − γ_t v while it sticks, then μ F_n,
// with δ_t held where the spring gives μ F_n with the dashpot: k_t δ_t + γ_t v = μ F_n.
TEST(LinearSpring, StickThenSlipAtTheCoulombLimit) {
  MaterialPair material{0.5, 0.73, 0.0, 0.1, 120.0};
  const double normal = 4.0, mass = 0.5, speed = 0.2, k_t = 120.0;
  const double gamma = 2 * 0.1 * std::sqrt(mass * k_t);
  const double slip_time = (0.5 * normal - gamma * speed) / (k_t * speed);  // when F_t reaches μ F_n
  const Vec3 n{{0, 0, 1}}, v{{speed, 0, 0}};
  Vec3 displacement{};
  ContactCounters counters;
  bool slid = false;
  for (int step = 1; step <= 200; ++step) {
    const double t = step * kStep;
    const Vec3 force =
        linear_tangential_force(displacement, n, v, normal, normal, 500.0, mass, material, kStep, counters);
    const double sticking = k_t * speed * t + gamma * speed;
    if (t < slip_time - 1e-9) {
      ASSERT_NEAR(force[0], -sticking, 1e-12) << "step " << step;
      ASSERT_EQ(counters.sliding, 0u) << "step " << step;
    } else {
      slid = true;
      ASSERT_NEAR(force[0], -0.5 * normal, 1e-12) << "step " << step;
      ASSERT_NEAR(k_t * displacement[0] + gamma * speed, 0.5 * normal, 1e-12) << "step " << step;
    }
    ASSERT_EQ(force[1], 0.0);
  }
  EXPECT_TRUE(slid);
  EXPECT_GT(counters.sliding, 0u);
  // Reversing the drive unloads the spring elastically at once (no Mindlin curve): the first
  // step back moves the force by 2 γ v plus k_t v Δt.
  const Vec3 before = displacement;
  const Vec3 back = linear_tangential_force(displacement, n, -v, normal, normal, 500.0, mass, material, kStep, counters);
  EXPECT_NEAR(back[0], -k_t * (before[0] - speed * kStep) + gamma * speed, 1e-12);
}

TEST(LinearSpring, StiffnessDefaultsToTwoSeventhsOfTheNormal) {
  const MaterialPair material{10.0, 0.73, 0.0, 0.0};  // k_t = 0: 2/7 k_N
  Vec2 displacement{{0.01, 0.0}};
  ContactCounters counters;
  const Vec2 force = linear_tangential_force(displacement, Vec2{{0, 1}}, Vec2{}, 1.0, 1.0, 700.0, 1.0, material, kStep,
                                             counters);
  EXPECT_NEAR(force[0], -200.0 * 0.01, 1e-12);
  EXPECT_NEAR(LinearTangential{}.displacement_limit(material, 0.0, 1.0, 700.0), 10.0 / 200.0, 1e-15);
}

TEST(LinearSpring, CoulombCapOnTheElasticPartConvention) {
  const MaterialPair material{0.5, 0.73, 0.0, 0.0, 100.0};
  ContactConventions elastic_cap;
  elastic_cap.coulomb_cap = CoulombCap::elastic;
  Vec2 displacement{{1.0, 0.0}};
  ContactCounters counters;
  const Vec2 force = linear_tangential_force(displacement, Vec2{{0, 1}}, Vec2{}, 2.0, 3.0, 500.0, 1.0, material, kStep,
                                             counters, elastic_cap);
  EXPECT_NEAR(norm(force), 0.5 * 2.0, 1e-12);
  EXPECT_NEAR(displacement[0], 0.01, 1e-12);  // reset to μ F_N / k_t
}

// The velocity of a sphere's surface point at lever·n from its centre.
Vec3 surface_velocity(const Particles<3>& p, std::size_t i, const Vec3& lever) {
  return p.velocity[i] + cross(p.angular_velocity[i], lever);
}

// Stiff (k_n = 2·10⁵), so that the contact is brief and the centre line turns by little while
// it lasts (by ~10⁻³ rad; at k_n = 2000 the turn alone moved the result by 8 %).
Settings sticking_impact_settings() {
  Settings s = scenes::quiet_box(3, HookeLaw{2e5});
  s.tangential = LinearTangential{};
  s.conventions.lever_arm = LeverArm::radius;
  s.conventions.wall = WallModel::plane;
  s.particle_pair = {100.0, 0.73, 0.0, 0.0};  // μ so large that the contact sticks throughout
  s.wall_pair = {100.0, 0.37, 0.0, 0.0};
  s.step = 2e-6;
  return s;
}

// With k_t = 2/7 k_n a sphere's tangential contact period (tangential mass 2m/7 against the
// wall, m/7 between two spheres) equals the normal one: an undamped impact that sticks ends
// after half a period of both, with the contact point's tangential velocity reversed.
TEST(LinearSpring, StickingImpactOnAWallReversesTheTangentialVelocity) {
  Simulation<3> sim(sticking_impact_settings());
  const double radius = 0.5;
  sim.add_particle(Vec3{{0, 0, radius + 0.01}}, Vec3{{0.3, 0.1, -0.5}}, Vec3{{0.0, 0.4, 0.0}}, 1.0);
  const Vec3 down{{0, 0, -radius}};
  const Vec3 before = surface_velocity(sim.particles(), 0, down);
  sim.run_until(0.1);
  ASSERT_GT(sim.particles().velocity[0][2], 0.0);  // it has bounced
  const Vec3 after = surface_velocity(sim.particles(), 0, down);
  for (int k = 0; k < 2; ++k) EXPECT_NEAR(after[k] / before[k], -1.0, 0.01) << "component " << k;
  EXPECT_NEAR(sim.particles().velocity[0][2], 0.5, 0.005);  // normal restitution 1
}

TEST(LinearSpring, StickingImpactOfTwoSpheresReversesTheTangentialVelocity) {
  Simulation<3> sim(sticking_impact_settings());
  sim.add_particle(Vec3{{-0.51, 0, 5}}, Vec3{{0.5, 0.2, 0.0}}, Vec3{{0.1, 0.0, 0.3}}, 1.0);
  sim.add_particle(Vec3{{0.51, 0, 5}}, Vec3{{-0.5, -0.1, 0.05}}, Vec3{{0.0, -0.2, 0.0}}, 1.0);
  // The relative velocity of the two surface points on the centre line, less its normal part,
  // taken where the contact starts and where it ends: the centre line turns as the spheres
  // pass each other (by 0.006 rad on the approach here, which alone moved the result by 2 %).
  auto tangential_relative = [&] {
    const auto& p = sim.particles();
    const Vec3 normal = (p.position[1] - p.position[0]) * (1.0 / norm(p.position[1] - p.position[0]));
    const Vec3 v = surface_velocity(p, 0, 0.5 * normal) - surface_velocity(p, 1, -0.5 * normal);
    return v - dot(v, normal) * normal;
  };
  while (sim.counters().contacts == 0) sim.step();  // the step that starts the contact
  const Vec3 before = tangential_relative();
  while (sim.counters().contacts > 0) sim.step();  // the step that ends it
  const Vec3 after = tangential_relative();
  EXPECT_NEAR(norm(after + before) / norm(before), 0.0, 0.01)
      << "before (" << before[0] << ", " << before[1] << ", " << before[2] << "), after (" << after[0] << ", "
      << after[1] << ", " << after[2] << ")";
}

// Grazing impacts, sticking and sliding, without damping: the spring returns at most the
// energy it took (sliding dissipates, a history left at separation is dropped), never more.
double energy_gain(bool wall, double angle_degrees, double friction) {
  Settings s = scenes::quiet_box(3, HookeLaw{2000.0});
  s.tangential = LinearTangential{};
  s.conventions.wall = WallModel::plane;
  s.particle_pair = {friction, 0.73, 0.0, 0.0};
  s.wall_pair = {friction, 0.37, 0.0, 0.0};
  s.step = 1e-4;
  Simulation<3> sim(s);
  const double angle = angle_degrees * std::numbers::pi / 180.0, speed = 1.0;
  const Vec3 velocity{{speed * std::cos(angle), 0.0, -speed * std::sin(angle)}};  // angle above the surface
  if (wall) {
    sim.add_particle(Vec3{{0, 0, 0.52}}, velocity, Vec3{{0.0, -1.0, 0.5}}, 1.0);
  } else {  // the second sphere at rest below, offset so the first strikes it obliquely
    sim.add_particle(Vec3{{-0.2, 0, 6.03}}, velocity, Vec3{{0.0, 1.0, 0.0}}, 1.0);
    sim.add_particle(Vec3{{0.0, 0, 5.0}}, Vec3{}, Vec3{}, 0.9);
  }
  auto energy = [&] { return sim.translational_kinetic_energy() + sim.rotational_kinetic_energy(); };
  const double start = energy();
  sim.run_until(2.0);
  EXPECT_EQ(sim.elastic_energy(), 0.0) << "still in contact";
  return energy() / start - 1.0;
}

TEST(LinearSpring, GrazingImpactsGainNoEnergy) {
  for (bool wall : {true, false})
    for (double angle : {2.0, 10.0, 45.0})
      for (double friction : {0.1, 0.6, 2.0})
        EXPECT_LE(energy_gain(wall, angle, friction), 1e-6)
            << (wall ? "wall" : "pair") << ", " << angle << " degrees, mu " << friction;
}

}  // namespace
}  // namespace hopperdem
