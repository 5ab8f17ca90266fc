// The measurement code against hand-computed cases (issue: measurements of SPEC §6): a known
// force on a known wall element, the solid fraction of known lattices, container volumes, the
// discharge-rate window, and the Beverloo fit.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "hopperdem/measure/fields.hpp"
#include "hopperdem/measure/residence.hpp"
#include "hopperdem/measure/theory.hpp"
#include "hopperdem/measure/wall_stress.hpp"
#include "hopperdem/session/run.hpp"

namespace hopperdem {
namespace {

template <int D>
ContactRecord<D> wall_contact(int patch, const Vec<D>& point, const Vec<D>& normal, const Vec<D>& force_on_particle) {
  return {true, 1, static_cast<std::uint64_t>(patch), point, normal, force_on_particle, 0.0, {}, {}, 0.0};
}

template <int D>
int patch_named(const Container<D>& c, const std::string& name) {
  for (std::size_t k = 0; k < c.patches.size(); ++k)
    if (c.patches[k].name == name) return static_cast<int>(k);
  return -1;
}

// 3D cylinder D = 14, elements 2σ tall: a particle pushed against the wall with 10 mg outward
// and held up by 3 mg of friction loads a band of area π·14·2: σ_n = 10/(28π), τ = +3/(28π).
TEST(WallStress, KnownForceOnACylinderBand) {
  const Container<3> c = build_hopper<3>({14.0, 9.0, 90.0, 20.0});
  WallStress<3> stress(c, 2.0);
  const int cylinder = patch_named(c, "cylinder");
  const Vec3 point{{0, 7, 5.0}}, normal{{0, 1, 0}};
  const Vec3 on_particle = -10.0 * normal + Vec3{{0, 0, 3.0}};  // wall pushes in, friction holds up
  stress.add({wall_contact<3>(cylinder, point, normal, on_particle)});
  stress.add({wall_contact<3>(cylinder, point, normal, on_particle)});  // two steps: the same mean
  bool found = false;
  for (const auto& e : stress.elements()) {
    if (e.patch != cylinder || e.height_low > 5.0 || e.height_high < 5.0) continue;
    found = true;
    EXPECT_NEAR(e.height_high - e.height_low, 2.0, 1e-12);
    EXPECT_NEAR(e.area, std::numbers::pi * 14.0 * 2.0, 1e-9);
    EXPECT_NEAR(stress.normal_stress(e), 10.0 / (28.0 * std::numbers::pi), 1e-12);
    EXPECT_NEAR(stress.tangential_stress(e), 3.0 / (28.0 * std::numbers::pi), 1e-12);  // pulls the wall down
  }
  EXPECT_TRUE(found);
  EXPECT_EQ(stress.steps(), 2u);
}

// 2D: the force per unit length on a 2σ element of the right wall; the base's radial bands.
TEST(WallStress, KnownForceOn2DWallAndBase) {
  const Container<2> c = build_hopper<2>({17.0, 10.0, 90.0, 30.0});
  WallStress<2> stress(c, 2.0);
  const int wall = patch_named(c, "wall_right"), base = patch_named(c, "base_right");
  stress.add({wall_contact<2>(wall, Vec2{{8.5, 3.0}}, Vec2{{1, 0}}, Vec2{{-4.0, 1.0}}),
              wall_contact<2>(base, Vec2{{6.0, 0.0}}, Vec2{{0, -1}}, Vec2{{0.0, 6.0}})});
  for (const auto& e : stress.elements()) {
    if (e.patch == wall && e.height_low <= 3.0 && e.height_high >= 3.0) {
      EXPECT_NEAR(stress.normal_stress(e), 4.0 / 2.0, 1e-12);
      EXPECT_NEAR(stress.tangential_stress(e), 1.0 / 2.0, 1e-12);
    }
    if (e.patch == base) {
      EXPECT_NEAR(e.area, 3.5 / std::round(3.5 / 2.0), 1e-12);
    }
  }
  double base_load = 0;
  for (const auto& e : stress.elements())
    if (e.patch == base) base_load += stress.normal_stress(e) * e.area;
  EXPECT_NEAR(base_load, 6.0, 1e-12);
  // The gate is not measured.
  for (const auto& e : stress.elements()) EXPECT_NE(e.patch_name, "gate");
}

// Square (2D) and simple cubic (3D) lattices of unit particles at spacing 1: the nominal and
// covered fractions are π/4 and π/6; at spacing 0.9 the discs overlap their 4 neighbours and
// the covered fraction is (π r² − 2 A_lens)/s², A_lens = 2r² acos(s/2r) − (s/2)√(4r² − s²).
template <int D>
Particles<D> lattice(double spacing, double extent) {
  Particles<D> p;
  ParticleId id = 0;
  const int n = static_cast<int>(extent / spacing);
  for (int i = -n; i <= n; ++i)
    for (int j = 0; j <= 2 * n; ++j)
      for (int k = -n; k <= (D == 3 ? n : -n); ++k) {
        Vec<D> x{};
        x[0] = i * spacing;
        if constexpr (D == 3) x[1] = k * spacing;
        x[D - 1] = j * spacing;
        p.add(id++, x, {}, {}, 1.0);
      }
  return p;
}

TEST(Packing, SolidFractionOfKnownLattices) {
  // Region edges half-way between lattice planes, so centre counting is exact.
  const Region region{4.5, 1.5, 7.5};
  const auto square = packing_in_region(lattice<2>(1.0, 10.0), {}, HookeLaw{}, region, 1, 40000);
  EXPECT_NEAR(square.covered, std::numbers::pi / 4, 0.01);
  EXPECT_NEAR(square.nominal, std::numbers::pi / 4, 1e-12);
  const auto cubic = packing_in_region(lattice<3>(1.0, 10.0), {}, HookeLaw{}, Region{3.0, 1.5, 7.5}, 1, 40000);
  EXPECT_NEAR(cubic.covered, std::numbers::pi / 6, 0.01);

  const double s = 0.9, r = 0.5;
  const double lens = 2 * r * r * std::acos(s / (2 * r)) - 0.5 * s * std::sqrt(4 * r * r - s * s);
  const auto dense = packing_in_region(lattice<2>(s, 10.0), {}, HookeLaw{}, Region{4.05, 1.35, 6.75}, 1, 40000);
  EXPECT_NEAR(dense.covered, (std::numbers::pi * r * r - 2 * lens) / (s * s), 0.01);
  EXPECT_NEAR(dense.nominal, std::numbers::pi * r * r / (s * s), 1e-9);
  EXPECT_GT(dense.nominal, dense.covered);  // overlaps counted twice in the nominal fraction
}

TEST(Packing, OverlapCorrectionInvertsTheLaw) {
  // CI: r̄ = F̄^{−1/(n+1)} (SPEC §6); Hooke: r̄ = 1 − F̄/k.
  EXPECT_NEAR(separation_at_load(ContinuousLaw{36, 1.2}, 5.0), std::pow(5.0, -1.0 / 37.0), 1e-9);
  EXPECT_NEAR(separation_at_load(HookeLaw{500}, 5.0), 1.0 - 5.0 / 500.0, 1e-9);
}

TEST(Container, MeasureBelowAHeight) {
  const double alpha = 19.0 * std::numbers::pi / 180;
  const Container<3> cone = build_hopper<3>({14, 9, 19, 50});
  const double h = cone.transition_height();
  const double frustum = std::numbers::pi * h / 3 * (4.5 * 4.5 + 4.5 * 7 + 49);
  EXPECT_NEAR(container_measure_below(cone, h), frustum, 1e-9);
  EXPECT_NEAR(container_measure_below(cone, h + 10), frustum + 49 * std::numbers::pi * 10, 1e-9);
  const Container<2> wedge = build_hopper<2>({17, 10, 19, 50});
  const double hw = 3.5 / std::tan(alpha);
  EXPECT_NEAR(container_measure_below(wedge, hw + 2), hw * (10 + 17) / 2 + 17 * 2, 1e-9);
}

TEST(DischargeRate, LeastSquaresOverTheWindow) {
  // One particle of mass 0.5 every 0.01 from t = 50: W = 50; the window skips 2 time units
  // and ends when 85 % of the 100 units of mass have left.
  std::vector<double> times, masses;
  for (int k = 0; k < 200; ++k) {
    times.push_back(50.0 + 0.01 * k);
    masses.push_back(0.5);
  }
  const DischargeRate r = mean_discharge_rate(times, masses, 49.0, 2.0, 0.85, 100.0);
  ASSERT_TRUE(r.valid);
  EXPECT_NEAR(r.rate, 50.0, 1e-6);
  EXPECT_NEAR(r.window_start, 51.0, 1e-12);
  EXPECT_NEAR(r.window_end, 50.0 + 0.01 * 169, 1e-9);  // the 170th particle brings 85
  EXPECT_TRUE(r.reached_end);
  // The same flow cut by time.stop after 150 particles (75 of the 100 units): a slope still, but
  // its window ended with the run, which the summary warns of.
  times.resize(150);
  masses.resize(150);
  const DischargeRate cut = mean_discharge_rate(times, masses, 49.0, 2.0, 0.85, 100.0);
  ASSERT_TRUE(cut.valid);
  EXPECT_NEAR(cut.rate, 50.0, 1e-6);
  EXPECT_FALSE(cut.reached_end);
}

TEST(BeverlooFit, RecoversTheConstants) {
  for (int dimension : {2, 3}) {
    std::vector<double> b{4, 6, 8, 10, 12}, w;
    for (double x : b) w.push_back(1.3 * theory::beverloo_rate(dimension, 0.6, 1.1, x, 1.5, 0.95));
    const theory::BeverlooFit fit = theory::fit_beverloo(dimension, b, w, 1.1, 0.95, 1.3);
    EXPECT_NEAR(fit.coefficient, 0.6, 1e-9);
    EXPECT_NEAR(fit.k, 1.5, 1e-9);
    EXPECT_NEAR(fit.r2, 1.0, 1e-12);
  }
}

// Residence times and the first-in-first-out index on event lists whose answers are known:
// Spearman's ρ is +1 in order, −1 reversed, 1 − 6Σd²/(n(n²−1)) = 0.6 with every rank off by one.
TEST(Residence, MeansSpreadAndFirstInFirstOut) {
  const std::vector<DischargeEvent> in_order{{1, 11, 1, 0, 0}, {2, 12, 1, 1, 0}, {3, 13, 1, 2, 0}, {4, 14, 1, 3, 0}};
  const auto r = residence_summary(in_order, 10.0);
  EXPECT_EQ(r["discharged"], 4);
  EXPECT_DOUBLE_EQ(r["from_open"]["mean"].get<double>(), 2.5);
  EXPECT_DOUBLE_EQ(r["from_open"]["sd"].get<double>(), std::sqrt(1.25));
  EXPECT_DOUBLE_EQ(r["from_insertion"]["mean"].get<double>(), 11.0);
  EXPECT_DOUBLE_EQ(r["from_insertion"]["sd"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(r["fifo_index"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(spearman({1, 2, 3, 4}, {40, 30, 20, 10}), -1.0);
  EXPECT_NEAR(spearman({1, 2, 3, 4}, {2, 1, 4, 3}), 0.6, 1e-12);
  EXPECT_TRUE(std::isnan(spearman({1}, {5})));
  EXPECT_EQ(ranks({3, 1, 3, 2}), (std::vector<double>{3.5, 1, 3.5, 2}));  // ties share their mean rank
  EXPECT_FALSE(residence_summary({}, 1.0).contains("fifo_index"));
}

}  // namespace
}  // namespace hopperdem
