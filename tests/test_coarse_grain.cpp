// Coarse-grained fields (measure/coarse_grain.*) against exact results: MercuryDPM's static
// balance of stacked spheres (mass, boundary force, stress and the momentum balance at every
// point), the density of a lattice, and a settled bed whose vertical stress carries its weight.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <numbers>
#include <random>

#include "hopperdem/measure/coarse_grain.hpp"
#include "hopperdem/measure/field_map.hpp"
#include "scenes.hpp"

namespace hopperdem {
namespace {

template <int D>
ContactRecord<D> contact(bool wall, ParticleId a, std::uint64_t b, const Vec<D>& point, const Vec<D>& force_on_a) {
  return {wall, a, b, point, {}, force_on_a, 0.0, {}, {}, 0.0};
}

// Three unit spheres stacked on a floor, at rest under g = 1 (as MercuryDPM's StaticBalance
// self-test): the floor pushes the lowest up with 3mg, each pair carries the weight above it.
struct StackedSpheres {
  Particles<3> particles;
  std::vector<ContactRecord<3>> records;
  double m = particle_mass<3>(1.0);
  Vec3 g{{0, 0, -1}};
  StackedSpheres() {
    for (int k = 0; k < 3; ++k) particles.add(k, Vec3{{0.1, -0.2, 0.5 + k}}, {}, {}, 1.0);
    records.push_back(contact<3>(true, 0, 0, Vec3{{0.1, -0.2, 0.0}}, Vec3{{0, 0, 3 * m}}));
    records.push_back(contact<3>(false, 0, 1, Vec3{{0.1, -0.2, 1.0}}, Vec3{{0, 0, -2 * m}}));
    records.push_back(contact<3>(false, 2, 1, Vec3{{0.1, -0.2, 2.0}}, Vec3{{0, 0, m}}));  // either order
  }
};

// Sums of a field over a cube grid of probes (midpoint rule) covering all of the stack's kernels.
template <class Field>
double integrate_over_stack(const GaussianKernel<3>& kernel, const StackedSpheres& s, Field field, double h) {
  std::vector<Vec3> points;
  const double reach = kernel.cutoff() + h;
  for (double x = 0.1 - reach; x < 0.1 + reach; x += h)
    for (double y = -0.2 - reach; y < -0.2 + reach; y += h)
      for (double z = -reach; z < 2.5 + reach; z += h) points.push_back(Vec3{{x + 0.5 * h, y + 0.5 * h, z + 0.5 * h}});
  double sum = 0;
  for (const auto& f : coarse_grain_at(kernel, points, s.particles, s.records)) sum += field(f);
  return sum * h * h * h;
}

TEST(CoarseGrain, StackedSpheresHaveTheirMassBoundaryForceAndStress) {
  const StackedSpheres s;
  const GaussianKernel<3> kernel(0.5, 3.0);
  const double h = 0.1, mg = s.m;
  EXPECT_NEAR(integrate_over_stack(kernel, s, [](const auto& f) { return f.density; }, h) / (3 * s.m), 1.0, 2e-3);
  EXPECT_NEAR(integrate_over_stack(kernel, s, [](const auto& f) { return f.boundary_force[2]; }, h) / (3 * mg), 1.0,
              2e-3);
  // ∫σ_zz dV = Σ f_z b_z: the pairs (2mg and mg over 1σ) and the floor (3mg over σ/2).
  EXPECT_NEAR(integrate_over_stack(kernel, s, [](const auto& f) { return f.contact_stress[8]; }, h) / (4.5 * mg),
              1.0, 2e-3);
  EXPECT_NEAR(integrate_over_stack(kernel, s, [](const auto& f) { return f.contact_stress[2]; }, h), 0.0, 1e-12);
}

// ∂_β σ_αβ = ρ g_α + t_α (compression-positive stress) at points all over the stack, by central
// differences; a point within a difference step of a kernel's cut-off sphere is skipped.
TEST(CoarseGrain, StackedSpheresBalanceMomentumAtEveryPoint) {
  const StackedSpheres s;
  for (const double width : {0.3, 0.5, 1.0}) {
    const GaussianKernel<3> kernel(width, 3.0);
    const double step = 1e-5;
    std::mt19937_64 random(3);
    std::uniform_real_distribution<double> lateral(-0.8, 0.8), height(-0.5, 3.0);
    int checked = 0;
    for (int n = 0; n < 400; ++n) {
      const Vec3 x{{0.1 + lateral(random), -0.2 + lateral(random), height(random)}};
      bool near_cutoff = false;
      for (std::size_t i = 0; i < 3; ++i)
        near_cutoff |= std::abs(norm(x - s.particles.position[i]) - kernel.cutoff()) < 10 * step;
      near_cutoff |= std::abs(norm(x - s.records[0].point) - kernel.cutoff()) < 10 * step;
      if (near_cutoff) continue;
      std::vector<Vec3> probes{x};
      for (int b = 0; b < 3; ++b)
        for (const double sign : {1.0, -1.0}) {
          Vec3 y = x;
          y[b] += sign * step;
          probes.push_back(y);
        }
      const auto f = coarse_grain_at(kernel, probes, s.particles, s.records);
      double scale = 0;
      for (const double v : f[0].contact_stress) scale = std::max(scale, std::abs(v));
      for (int a = 0; a < 3; ++a) {
        double divergence = 0;
        for (int b = 0; b < 3; ++b)
          divergence += (f[1 + 2 * b].contact_stress[a * 3 + b] - f[2 + 2 * b].contact_stress[a * 3 + b]) / (2 * step);
        const double body = f[0].density * s.g[a] + f[0].boundary_force[a];
        EXPECT_NEAR(divergence, body, 1e-5 * (scale / width + std::abs(body)) + 1e-9)
            << "w " << width << " at " << x[0] << ", " << x[1] << ", " << x[2] << " component " << a;
      }
      ++checked;
    }
    EXPECT_GT(checked, 300);
  }
}

// A mixture's fines map: a square lattice of spacing 1 whose columns alternate between discs
// of σ (species 0) and σ/2 (species 1, a quarter of the mass). With w = 2 (the period) the
// images add up to constants: the fines carry 1/5 of the density everywhere; without a fines
// species nothing is summed apart.
TEST(CoarseGrain, AMixturesFinesShareIsItsMassShare) {
  Particles<2> p;
  ParticleId id = 0;
  for (int i = -30; i < 30; ++i)
    for (int j = -30; j < 30; ++j) {
      const bool fine = (i + 30) % 2 == 1;
      p.add(id++, Vec2{{1.0 * i, 1.0 * j}}, {}, 0.0, fine ? 0.5 : 1.0, 0.0, fine ? 1 : 0);
    }
  const std::vector<Vec2> probes{Vec2{{0.0, 0.0}}, Vec2{{0.5, 0.25}}, Vec2{{-3.3, 2.7}}};
  const auto f = coarse_grain_at(GaussianKernel<2>(2.0, 5.0), probes, p, {}, 1);
  for (const auto& x : f) EXPECT_NEAR(x.fines_density / x.density, 0.2, 1e-4);
  for (const auto& x : coarse_grain_at(GaussianKernel<2>(2.0, 5.0), probes, p, {})) EXPECT_EQ(x.fines_density, 0.0);
}

// A simple cubic lattice of spacing a: with w = a the Gaussian's images add up to a constant
// (the ripple is of order exp(−2π² w²/a²)), m/a³ everywhere; with the default w = a/2 the mean
// over a cell is still exact.
TEST(CoarseGrain, ALatticeHasItsExactDensity) {
  Particles<3> p;
  ParticleId id = 0;
  for (int i = -8; i <= 8; ++i)
    for (int j = -8; j <= 8; ++j)
      for (int k = -8; k <= 8; ++k) p.add(id++, Vec3{{1.0 * i, 1.0 * j, 1.0 * k}}, {}, {}, 1.0);
  const double exact = particle_mass<3>(1.0);
  std::vector<Vec3> cell;
  const int n = 8;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) cell.push_back(Vec3{{(i + 0.5) / n, (j + 0.5) / n, (k + 0.5) / n}});
  {
    const auto f = coarse_grain_at(GaussianKernel<3>(1.0, 5.0), cell, p, {});
    for (const auto& x : f) EXPECT_NEAR(x.density / exact, 1.0, 1e-5);
  }
  const auto f = coarse_grain_at(GaussianKernel<3>(0.5, 3.0), cell, p, {});
  double mean = 0, low = INFINITY, high = 0;
  for (const auto& x : f) {
    mean += x.density / f.size();
    low = std::min(low, x.density);
    high = std::max(high, x.density);
  }
  EXPECT_NEAR(mean / exact, 1.0, 2e-3);
  EXPECT_GT(high - low, 1e-3 * exact);  // the narrower kernel does see the lattice
}

// A 2D bed settled in a box: on a line just above the floor (farther than the kernel's reach
// from the floor's contacts and the lowest centres) ∫σ_yy dx is the weight less what the side
// walls' friction holds up, and a width sweep barely moves the interior's fields.
class SettledBed : public ::testing::Test {
protected:
  static void SetUpTestSuite() {
    Settings s = scenes::quiet_box(2);
    s.box = {10.0, 10.0, 30.0};
    s.gravity = {0.0, -1.0};
    s.particle_pair = {0.5, 0.73, 0.5, 0.5};
    s.wall_pair = {0.5, 0.37, 0.5, 0.5};
    sim_ = std::make_unique<Simulation<2>>(s);
    std::mt19937_64 random(5);
    std::uniform_real_distribution<double> jitter(-0.05, 0.05), size(0.9, 1.0);
    for (int row = 0; row < 20; ++row)
      for (int k = 0; k < 9; ++k)
        sim_->add_particle(Vec2{{-4.2 + k * 1.05 + (row % 2) * 0.4 + jitter(random), 0.6 + 1.1 * row}}, {}, 0.0,
                           size(random));
    sim_->run_until(60.0);
    sim_->record_contacts(Simulation<2>::Recording::all);
    sim_->step();
  }
  static void TearDownTestSuite() { sim_.reset(); }
  static std::unique_ptr<Simulation<2>> sim_;
};
std::unique_ptr<Simulation<2>> SettledBed::sim_;

TEST_F(SettledBed, VerticalStressOverTheFloorCarriesTheWeight) {
  const auto& p = sim_->particles();
  double weight = 0, lowest = INFINITY, kinetic = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    weight += p.mass[i];
    lowest = std::min(lowest, p.position[i][1]);
    kinetic += 0.5 * p.mass[i] * norm2(p.velocity[i]);
  }
  ASSERT_LT(kinetic, 1e-6 * weight);
  double held_by_walls = 0;
  for (const auto& r : sim_->contact_records())
    if (r.wall && r.point[1] > 0.1) held_by_walls += r.force_on_a[1];
  EXPECT_GT(std::abs(held_by_walls), 0.01 * weight);  // the side walls' friction does matter (either way)
  const GaussianKernel<2> kernel(0.03, 3.0);
  const double line = 0.5 * lowest, h = 0.002;
  ASSERT_GT(lowest - line, kernel.cutoff());
  std::vector<Vec2> points;
  for (double x = -5.0; x < 5.0; x += h) points.push_back(Vec2{{x + 0.5 * h, line}});
  double carried = 0;
  for (const auto& f : coarse_grain_at(kernel, points, p, sim_->contact_records())) carried += f.contact_stress[3] * h;
  EXPECT_NEAR(carried / (weight - held_by_walls), 1.0, 1e-3);
}

TEST_F(SettledBed, AWidthSweepBarelyChangesTheInteriorFields) {
  const auto& p = sim_->particles();
  std::vector<Vec2> band;  // the bed's interior: 2σ from the walls, 3σ from floor and surface
  for (double x = -3.0; x <= 3.0; x += 0.05)
    for (double y = 3.0; y <= 9.0; y += 0.05) band.push_back(Vec2{{x, y}});
  std::vector<double> density, vertical;
  for (const double width : {0.5, 0.75, 1.0}) {
    double rho = 0, syy = 0;
    for (const auto& f : coarse_grain_at(GaussianKernel<2>(width, 3.0), band, p, sim_->contact_records())) {
      rho += f.density / band.size();
      syy += f.contact_stress[3] / band.size();
    }
    density.push_back(rho);
    vertical.push_back(syy);
  }
  for (std::size_t k = 1; k < density.size(); ++k) {
    EXPECT_NEAR(density[k] / density[0], 1.0, 0.01) << "width " << k;  // measured: 0.3 %, 0.2 %
    // g++'s bed: 0.9 %, 2.0 %; clang's (the sanitized build settles another bed): 3.7 % at 1σ
    EXPECT_NEAR(vertical[k] / vertical[0], 1.0, 0.05) << "width " << k;
  }
}


// The sums are the same bits on one thread and on three (each pixel is summed by one thread).
TEST_F(SettledBed, FieldsAreTheSameOnAnyNumberOfThreads) {
  const FieldGridGeometry grid = field_grid_geometry(FieldSettings{}, FieldGrid::plane, sim_->container());
  std::vector<std::vector<CgSums<2>>> results;
  for (const int threads : {1, 3}) {
    const GaussianKernel<2> kernel(0.5, 3.0);
    CoarseGrainer<2> grainer(kernel, std::make_shared<const SampleGrid<2>>(kernel.cutoff(), field_sample_points<2>(grid)),
                             grid.pixels());
    grainer.add(sim_->particles(), sim_->contact_records(), threads);
    results.emplace_back();
    for (std::size_t k = 0; k < grid.pixels(); ++k) results.back().push_back(grainer.sums(k));
  }
  ASSERT_EQ(results[0].size(), results[1].size());
  EXPECT_EQ(std::memcmp(results[0].data(), results[1].data(), results[0].size() * sizeof(CgSums<2>)), 0);
}

// The r–z map's rings average the azimuth: a uniform lattice's density is the same in every
// ring, and the map's velocity is in (r, θ, z): a bed spinning about the axis at ω has v_θ = ω r.
TEST(FieldMap, RingsAverageTheAzimuthInTheirOwnBasis) {
  Settings s;
  const Container<3> c = build_hopper<3>({10.0, 6.0, 90.0, 6.0});
  const FieldGridGeometry grid = field_grid_geometry(s.fields, FieldGrid::axisymmetric, c);
  EXPECT_EQ(grid.columns, 10);
  EXPECT_EQ(grid.rows, 12);
  Particles<3> p;
  ParticleId id = 0;
  const double omega = 0.3;
  for (int i = -9; i <= 9; ++i)
    for (int j = -9; j <= 9; ++j)
      for (int k = -4; k <= 10; ++k) {
        const Vec3 x{{0.7 * i, 0.7 * j, 0.7 * k}};
        p.add(id++, x, Vec3{{-omega * x[1], omega * x[0], 0.0}}, {}, 0.7);
      }
  const GaussianKernel<3> kernel(0.7, 5.0);
  CoarseGrainer<3> grainer(kernel, std::make_shared<const SampleGrid<3>>(kernel.cutoff(), field_sample_points<3>(grid)),
                           grid.pixels());
  grainer.add(p, {});
  const FieldImage image = derive_fields(grid, grainer);
  const auto& density = image.array("density").values;
  const auto& velocity = image.array("velocity").values;
  const double exact = particle_mass<3>(0.7) / (0.7 * 0.7 * 0.7);
  for (int k = 2; k < 6; ++k)
    for (int i = 0; i < 8; ++i) {
      const std::size_t px = k * grid.columns + i;
      EXPECT_NEAR(density[px] / exact, 1.0, 1e-4) << "ring " << i << " row " << k;
      EXPECT_NEAR(velocity[3 * px + 0], 0.0, 1e-4);                   // v_r
      EXPECT_NEAR(velocity[3 * px + 1], omega * grid.lateral(i), 2e-3);  // v_θ
      EXPECT_NEAR(velocity[3 * px + 2], 0.0, 1e-9);                   // v_z
    }
}

// The flow pattern of a made-up map of a flat-bottomed 2D hopper: a dead zone resting on the
// base in each corner, bounded by a 45° line from the orifice's edge, moving material elsewhere.
TEST(FieldMap, FlowPatternReadsADeadZoneItsAngleAndTheVerdict) {
  Settings s;
  s.dimension = 2;
  s.hopper = {20.0, 6.0, 90.0, 20.0};
  const Container<2> c = build_hopper<2>(s.hopper);
  FieldImage image;
  image.grid = field_grid_geometry(s.fields, FieldGrid::plane, c);
  image.dimension = 2;
  const FieldGridGeometry& g = image.grid;
  std::vector<double> solid(g.pixels(), 0.0), speed(g.pixels(), 0.0), friction(g.pixels(), 0.5);
  for (int k = 0; k < g.rows; ++k)
    for (int i = 0; i < g.columns; ++i) {
      const std::size_t px = k * g.columns + i;
      const double x = std::abs(g.lateral(i)), z = g.height(k);
      if (z > 15.0) continue;  // above the bed
      solid[px] = 0.8;
      const bool dead = x - 3.0 > z;  // beyond the 45° line from the orifice's edge
      speed[px] = dead ? 1e-4 : (z < 1.0 && x < 3.0 ? 2.0 : 0.5);
    }
  image.arrays = {{"solid_fraction", 1, solid}, {"speed", 1, speed}, {"mobilised_friction", 1, friction}};
  FlowPattern f = flow_pattern(image, s, 0.8);
  EXPECT_EQ(f.verdict, "funnel flow");
  EXPECT_NEAR(f.outlet_speed, 2.0, 1e-12);
  ASSERT_TRUE(f.boundary_angle.has_value());
  EXPECT_NEAR(*f.boundary_angle, 45.0, 2.5);  // to a pixel: 0.5σ over 7σ is 2.1°
  EXPECT_NEAR(f.dead_zone_height, 7.0, 0.6);  // the dead zone meets the wall (x = 10) at z = 7
  EXPECT_NEAR(f.internal_friction_angle, 30.0, 1e-9);  // asin 0.5
  ASSERT_EQ(f.mass_flow_index.size(), 3u);
  EXPECT_NEAR(f.mass_flow_index[1].second, 1.0, 1e-12);  // at mid-height wall and axis move alike
  // The same hopper with every pixel moving: mass flow, no boundary.
  for (int k = 0; k < g.rows; ++k)
    for (int i = 0; i < g.columns; ++i) speed[k * g.columns + i] = std::max(speed[k * g.columns + i], 0.5);
  image.arrays[1].values = speed;
  f = flow_pattern(image, s, 0.8);
  EXPECT_EQ(f.verdict, "mass flow");
  EXPECT_FALSE(f.boundary_angle.has_value());
  EXPECT_EQ(f.stagnant_fraction, 0.0);
}

}  // namespace
}  // namespace hopperdem
