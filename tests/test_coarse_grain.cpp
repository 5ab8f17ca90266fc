// Coarse-grained fields (measure/coarse_grain.*) against exact results: MercuryDPM's static
// balance of stacked spheres (mass, boundary force, stress and the momentum balance at every
// point), the density of a lattice, and a settled bed whose vertical stress carries its weight;
// in a periodic box, fields that wrap across the seam.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <numbers>
#include <random>

#include "hopperdem/measure/coarse_grain.hpp"
#include "hopperdem/measure/field_map.hpp"
#include "hopperdem/measure/run_measurements.hpp"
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

// ---------------------------------------------------------------- periodic boxes
// A box periodic along every horizontal axis, [-5, 5) across, 8σ tall, its fields on.
template <int D>
Settings periodic_fields_box() {
  Settings s = scenes::quiet_box(D);
  s.box = {10.0, 10.0, 8.0};
  s.periodic = {true, D == 3};
  s.open = 10.0;
  return s;
}

template <int D>
Periodicity<D> periodic_fields_period() {
  return build_container<D>(periodic_fields_box<D>()).periodic;
}

template <int D>
Vec<D> at(double x, double y, double z) {
  if constexpr (D == 2) return {{x, z}};
  else return {{x, y, z}};
}

// Probes at the centres of squares (cubes) of side h that tile one period along each
// horizontal axis, `beyond` more on either side, and [0, top) in height: x fastest, height
// slowest, `across` along each horizontal axis.
template <int D>
struct Probes {
  std::vector<Vec<D>> points;
  int across = 0, rows = 0;
  std::size_t index(int i, int j, int k) const {
    return (static_cast<std::size_t>(k) * (D == 3 ? across : 1) + (D == 3 ? j : 0)) * across + i;
  }
};
template <int D>
Probes<D> probes_over_period(const Periodicity<D>& periodic, double h, double top, int beyond = 0) {
  Probes<D> probes;
  const int per_period = static_cast<int>(std::lround(periodic.period[0] / h));
  probes.across = per_period + 2 * beyond;
  probes.rows = static_cast<int>(std::lround(top / h));
  const auto lateral = [&](int i) { return periodic.lower[0] + (i - beyond + 0.5) * h; };
  for (int k = 0; k < probes.rows; ++k)
    for (int j = 0; j < (D == 3 ? probes.across : 1); ++j)
      for (int i = 0; i < probes.across; ++i) probes.points.push_back(at<D>(lateral(i), lateral(j), (k + 0.5) * h));
  return probes;
}

template <class Dimension>
class PeriodicFields : public ::testing::Test {};
using Dimensions = ::testing::Types<std::integral_constant<int, 2>, std::integral_constant<int, 3>>;
class DimensionName {
public:
  template <class T>
  static std::string GetName(int) { return std::to_string(T::value) + "D"; }
};
TYPED_TEST_SUITE(PeriodicFields, Dimensions, DimensionName);

// The map's columns tile one period from the lower seam: a box 10.2σ across (not a whole
// number of 0.5σ pixels) gets 20 columns of 0.51σ, none beyond a seam and no gap at one.
TYPED_TEST(PeriodicFields, TheMapsColumnsTileOnePeriod) {
  constexpr int D = TypeParam::value;
  Settings s = periodic_fields_box<D>();
  s.box = {10.2, 10.2, 8.0};
  const FieldGridGeometry g =
      field_grid_geometry(s.fields, resolve_field_grid<D>(s.fields.grid, s), build_container<D>(s));
  EXPECT_EQ(g.columns, 20);
  EXPECT_NEAR(g.spacing, 0.51, 1e-15);
  EXPECT_NEAR(g.lateral(0) - 0.5 * g.spacing, -5.1, 1e-12);
  EXPECT_NEAR(g.lateral(g.columns - 1) + 0.5 * g.spacing, 5.1, 1e-12);
  EXPECT_EQ(g.rows, 16);  // 8σ in pixels of the fitted spacing
}

// A uniform layer, a lattice of spacing 0.5σ filling the period, through a run's measurements
// (the fields get the container's period there): every column of a row sits at the same offset
// from the lattice, so the columns next to the seam have the interior's density, to rounding
// (the same terms summed in another order: 1e-12 leaves a thousand times the rounding of a
// sum of ~10² terms). In 2D the map is the whole plane and holds all the mass: each particle
// puts h² Σ φ over the pixels' offsets from it, summed here from the kernel.
TYPED_TEST(PeriodicFields, AUniformLayerHasTheInteriorDensityAtTheSeamAndAllItsMass) {
  constexpr int D = TypeParam::value;
  const Settings s = periodic_fields_box<D>();
  const Container<D> c = build_container<D>(s);
  const double a = 0.5;
  Particles<D> p;
  ParticleId id = 0;
  for (int k = 0; k < 6; ++k)
    for (int j = 0; j < (D == 3 ? 20 : 1); ++j)
      for (int i = 0; i < 20; ++i) p.add(id++, at<D>(-5.0 + a * i, -5.0 + a * j, 2.0 + a * k), {}, {}, a);
  RunMeasurements<D> measurements(s, c);
  const std::vector<ContactRecord<D>> records;
  measurements.after_step(OutputState<D>{s.open + s.static_window[0] + s.fields.interval, p, records, {}});
  const auto images = measurements.field_images();
  ASSERT_EQ(images.size(), 1u);
  const FieldImage& image = images[0].second;
  const FieldGridGeometry& g = image.grid;
  ASSERT_EQ(g.columns, 20);
  const auto& density = image.array("density").values;
  double largest = 0, total = 0;
  for (const double rho : density) largest = std::max(largest, rho), total += rho;
  ASSERT_GT(largest, 0.0);
  for (int k = 0; k < g.rows; ++k) {
    const double interior = density[k * g.columns + g.columns / 2];
    for (int i = 0; i < g.columns; ++i)
      EXPECT_NEAR(density[k * g.columns + i], interior, 1e-12 * largest) << "column " << i << " row " << k;
  }
  if constexpr (D == 2) {
    const GaussianKernel<2> kernel(s.fields.width, s.fields.cutoff);
    double share = 0;  // h² Σ φ: the pixels sit half a pixel off the lattice in x and in height
    for (int i = -10; i < 10; ++i)
      for (int k = -10; k < 10; ++k) share += kernel.at(std::pow((i + 0.5) * a, 2) + std::pow((k + 0.5) * a, 2)) * a * a;
    double mass = 0;
    for (std::size_t i = 0; i < p.size(); ++i) mass += p.mass[i];
    EXPECT_NEAR(total * g.spacing * g.spacing / (share * mass), 1.0, 1e-12);
  }
}

// Particles anywhere across the period, some up to a skin beyond a seam (as between rebuilds):
// summed over one period the field holds their mass, and it is the sum over all of space of
// the unwrapped field, term for term (to 1e-12: rounding). The mass itself to 2e-5, the
// midpoint rule's error on the kernel cut off at 4 widths with h = w/2 (measured: 4e-6 in 2D, 1e-6 in 3D).
TYPED_TEST(PeriodicFields, OnePeriodHoldsTheParticlesMass) {
  constexpr int D = TypeParam::value;
  const Periodicity<D> periodic = periodic_fields_period<D>();
  const GaussianKernel<D> kernel(0.5, 4.0);
  const double h = 0.25, top = 6.0;
  std::mt19937_64 random(11);
  std::uniform_real_distribution<double> across(-5.3, 5.3), height(2.5, 3.5);
  Particles<D> p;
  double mass = 0;
  for (ParticleId id = 0; id < 24; ++id) {
    p.add(id, at<D>(across(random), across(random), height(random)), {}, {}, 1.0);
    mass += p.mass.back();
  }
  const Probes<D> period = probes_over_period(periodic, h, top);
  const int beyond = static_cast<int>(std::ceil((0.3 + kernel.cutoff()) / h));
  const Probes<D> space = probes_over_period(periodic, h, top, beyond);
  double folded = 0, unwrapped = 0;
  for (const auto& f : coarse_grain_at(kernel, period.points, p, {}, -1, periodic)) folded += f.density;
  for (const auto& f : coarse_grain_at(kernel, space.points, p, {})) unwrapped += f.density;
  EXPECT_NEAR(folded / unwrapped, 1.0, 1e-12);
  EXPECT_NEAR(folded * std::pow(h, D) / mass, 1.0, 2e-5);
}

// Particles, their velocities and contacts (pairs and a floor contact) shifted by half a
// period, wrapped back into it but for those near the lower seam, left a skin beyond the
// upper one: the fields are the same fields, shifted by half the columns, to rounding.
TYPED_TEST(PeriodicFields, HalfAPeriodsShiftShiftsTheFields) {
  constexpr int D = TypeParam::value;
  const Periodicity<D> periodic = periodic_fields_period<D>();
  const GaussianKernel<D> kernel(0.5, 3.0);
  std::mt19937_64 random(7);
  std::uniform_real_distribution<double> across(-5.0, 5.0), height(1.0, 4.0), unit(-1.0, 1.0);
  Particles<D> p;
  const int n = D == 2 ? 40 : 120;
  for (ParticleId id = 0; id < n; ++id)
    p.add(id, at<D>(across(random), across(random), height(random)), at<D>(unit(random), unit(random), unit(random)),
          {}, 1.0);
  // Every pair of nearest images within 1.2σ is a contact, with a made-up force.
  std::vector<ContactRecord<D>> records;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j)
      if (norm2(periodic.nearest(p.position[i] - p.position[j])) < 1.44)
        records.push_back(contact<D>(false, p.id[i], p.id[j], {}, at<D>(unit(random), unit(random), unit(random))));
  ASSERT_GT(records.size(), 10u);
  Particles<D> shifted = p;
  for (auto& x : shifted.position) {
    ImageCount unused{};
    x[0] += 5.0;
    if constexpr (D == 3) x[1] += 5.0;
    periodic.wrap(x, unused);
    for (int k = 0; k < D - 1; ++k)
      if (x[k] < -4.7) x[k] += 10.0;
  }
  // The floor's contact with the lowest particle, at its foot.
  std::size_t lowest = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.position[i][D - 1] < p.position[lowest][D - 1]) lowest = i;
  auto foot = [&](const Particles<D>& q) {
    Vec<D> x = q.position[lowest];
    x[D - 1] = 0.0;
    return contact<D>(true, q.id[lowest], 0, x, at<D>(0.1, 0.2, 1.0));
  };
  std::vector<ContactRecord<D>> shifted_records = records;
  records.push_back(foot(p));
  shifted_records.push_back(foot(shifted));
  const Probes<D> probes = probes_over_period(periodic, 0.5, 6.0);
  const auto f = coarse_grain_at(kernel, probes.points, p, records, -1, periodic);
  const auto g = coarse_grain_at(kernel, probes.points, shifted, shifted_records, -1, periodic);
  auto values = [](const CgSums<D>& x) {
    std::vector<double> v{x.density};
    for (int k = 0; k < D; ++k) v.push_back(x.momentum[k]), v.push_back(x.boundary_force[k]);
    v.insert(v.end(), x.contact_stress.begin(), x.contact_stress.end());
    return v;
  };
  std::vector<double> largest(values(f[0]).size(), 0.0);
  for (const auto& x : f)
    for (std::size_t c = 0; c < largest.size(); ++c) largest[c] = std::max(largest[c], std::abs(values(x)[c]));
  const int half = probes.across / 2;
  int compared = 0;
  for (int k = 0; k < probes.rows; ++k)
    for (int j = 0; j < (D == 3 ? probes.across : 1); ++j)
      for (int i = 0; i < probes.across; ++i) {
        const auto before = values(f[probes.index(i, j, k)]);
        const auto after = values(g[probes.index((i + half) % probes.across, D == 3 ? (j + half) % probes.across : 0, k)]);
        for (std::size_t c = 0; c < before.size(); ++c)
          if (std::abs(after[c] - before[c]) > 1e-12 * largest[c]) {
            ADD_FAILURE() << "component " << c << " at " << i << ", " << j << ", " << k << ": " << before[c] << " before, "
                          << after[c] << " shifted";
            return;
          }
        ++compared;
      }
  EXPECT_EQ(compared, static_cast<int>(probes.points.size()));
}

// A pair straddling the seam, its second particle wrapped to the far side or a skin beyond the
// seam, has the contact stress of the same pair inside, moved by half a period: the nearest
// images' branch, its line folded back through the other side (3D: across a corner).
TYPED_TEST(PeriodicFields, APairAcrossTheSeamHasTheStressOfTheSamePairInside) {
  constexpr int D = TypeParam::value;
  const Periodicity<D> periodic = periodic_fields_period<D>();
  const GaussianKernel<D> kernel(0.5, 3.0);
  const Vec<D> force = at<D>(-0.7, 0.3, -0.4);
  auto stress = [&](const Vec<D>& a, const Vec<D>& b, const Probes<D>& probes) {
    Particles<D> p;
    p.add(0, a, {}, {}, 1.0);
    p.add(1, b, {}, {}, 1.0);
    return coarse_grain_at(kernel, probes.points, p, {contact<D>(false, 0, 1, {}, force)}, -1, periodic);
  };
  const Probes<D> probes = probes_over_period(periodic, 0.5, 5.0);
  const auto inside = stress(at<D>(-0.3, -0.2, 2.0), at<D>(0.25, 0.3, 2.4), probes);
  double largest = 0;
  for (const auto& x : inside)
    for (const double v : x.contact_stress) largest = std::max(largest, std::abs(v));
  ASSERT_GT(largest, 0.0);
  const int half = probes.across / 2;
  for (const double far_side : {-4.75, 5.25}) {  // b wrapped, or beyond the seam
    const auto across = stress(at<D>(4.7, 4.8, 2.0), at<D>(far_side, far_side + 0.05, 2.4), probes);
    for (int k = 0; k < probes.rows; ++k)
      for (int j = 0; j < (D == 3 ? probes.across : 1); ++j)
        for (int i = 0; i < probes.across; ++i) {
          const auto& x = inside[probes.index(i, j, k)].contact_stress;
          const auto& y = across[probes.index((i + half) % probes.across, D == 3 ? (j + half) % probes.across : 0, k)]
                              .contact_stress;
          for (int c = 0; c < D * D; ++c)
            ASSERT_NEAR(y[c], x[c], 1e-12 * largest) << "b at " << far_side << ", component " << c << " at " << i << ", "
                                                     << j << ", " << k;
        }
  }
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

// An empty map of the analytic hopper `shape`, for made-up flow patterns.
template <int D>
FieldImage empty_map(Settings& s, const HopperShape& shape) {
  s.dimension = D;
  s.hopper = shape;
  FieldImage image;
  image.grid = field_grid_geometry(s.fields, D == 2 ? FieldGrid::plane : FieldGrid::axisymmetric, build_hopper<D>(shape));
  image.dimension = D;
  return image;
}

// The flow pattern of a made-up map of a flat-bottomed 2D hopper: a dead zone resting on the
// base in each corner, bounded by a 45° line from the orifice's edge, moving material elsewhere.
TEST(FieldMap, FlowPatternReadsADeadZoneItsAngleAndTheVerdict) {
  Settings s;
  FieldImage image = empty_map<2>(s, {20.0, 6.0, 90.0, 20.0});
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
  EXPECT_TRUE(f.stagnant_wall.empty());
  // Nothing flowing (a gate never opened): every speed at rest, the outlet's too. Not "mass
  // flow" (every pixel as fast as a still outlet), but no flow.
  for (double& v : speed) v = 1e-5;
  image.arrays[1].values = speed;
  f = flow_pattern(image, s, 0.8);
  EXPECT_EQ(f.verdict, "no flow");
  EXPECT_TRUE(f.stagnant_wall.empty());
}

// A 30° cone's map (axisymmetric) whose bed rests on the wall halfway up the cone, z = 6 to 12,
// moving below (near the outlet) and above: funnel flow, though the wall moves at the bed's
// bottom, where the old search from the bottom up stopped. The stretch is where it was put,
// and its share of the wall's length is the cone's 6/cos 30° over the whole wall's.
TEST(FieldMap, FlowPatternFindsADeadZoneHalfwayUpACone) {
  Settings s;
  FieldImage image = empty_map<3>(s, {20.0, 6.0, 30.0, 30.0});
  const FieldGridGeometry& g = image.grid;
  const double degree = std::numbers::pi / 180.0;
  const double tan_alpha = std::tan(30.0 * degree), transition = 7.0 / tan_alpha, top = 20.0;
  std::vector<double> solid(g.pixels(), 0.0), speed(g.pixels(), 0.0), friction(g.pixels(), 0.5);
  auto wall_at = [&](double z) { return z < transition ? 3.0 + z * tan_alpha : 10.0; };
  auto fill = [&](double band_low, double band_high) {
    for (int k = 0; k < g.rows; ++k)
      for (int i = 0; i < g.columns; ++i) {
        const std::size_t px = k * g.columns + i;
        const double r = g.lateral(i), z = g.height(k);
        solid[px] = z > 0 && z < top && r < wall_at(z) ? 0.8 : 0.0;
        const bool dead = z > band_low && z < band_high && r > wall_at(z) - 1.5;
        speed[px] = solid[px] == 0 ? 0.0 : dead ? 1e-4 : z < 1.0 && r < 3.0 ? 2.0 : 0.5;
      }
    image.arrays = {{"solid_fraction", 1, solid}, {"speed", 1, speed}, {"mobilised_friction", 1, friction}};
  };
  fill(6.0, 12.0);
  FlowPattern f = flow_pattern(image, s, 0.8);
  EXPECT_EQ(f.verdict, "funnel flow");
  ASSERT_EQ(f.stagnant_wall.size(), 1u);
  EXPECT_NEAR(f.stagnant_wall[0].from_height, 6.0, 0.5);
  EXPECT_NEAR(f.stagnant_wall[0].to_height, 12.0, 0.5);
  EXPECT_NEAR(f.stagnant_wall[0].from_lateral, wall_at(6.0), 0.5);
  const double cone_wall = transition / std::cos(30.0 * degree), wall = cone_wall + (top - transition);
  EXPECT_NEAR(f.stagnant_wall_fraction, (6.0 / std::cos(30.0 * degree)) / wall, 0.05);
  EXPECT_NEAR(f.dead_zone_height, 12.0, 0.5);
  // A stagnant stretch shorter than a particle is noise, not a dead zone.
  fill(6.0, 6.6);
  f = flow_pattern(image, s, 0.8);
  EXPECT_EQ(f.verdict, "mass flow");
}

}  // namespace
}  // namespace hopperdem
