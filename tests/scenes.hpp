#pragma once
// Scenes shared by the tests (and later the benchmarks): small, fully specified settings.
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "hopperdem/sim/simulation.hpp"

namespace hopperdem::scenes {

// A box with no gravity, no damping and no friction unless the test asks for them.
inline Settings quiet_box(int dimension, NormalLaw law = HookeLaw{500.0}) {
  Settings s;
  s.dimension = dimension;
  s.container = ContainerKind::box;
  s.box = {40.0, 40.0, 40.0};
  s.law = law;
  s.particle_pair = {0.0, 0.73, 0.0, 0.0};
  s.wall_pair = {0.0, 0.37, 0.0, 0.0};
  s.gravity.assign(dimension, 0.0);
  s.fill.method = FillMethod::none;  // the test adds the particles
  s.count = 0;
  s.open = 1e9;
  s.stop = 2e9;
  s.sizes.polydispersity = 0.0;
  return s;
}

// The square [-half, half]² at height 0 as n × n cells of two triangles each; `jitter` moves
// each inner corner at random within the plane (an irregular triangulation of the same plane).
inline TriangleMesh floor_mesh(double half, int n, double jitter = 0.0) {
  TriangleMesh mesh;
  std::mt19937_64 random(3);
  std::uniform_real_distribution<double> offset(-jitter, jitter);
  const double step = 2 * half / n;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const bool inner = i > 0 && i < n && j > 0 && j < n;
      mesh.vertices.push_back(Vec3{{-half + i * step + (inner ? offset(random) * step : 0.0),
                                   -half + j * step + (inner ? offset(random) * step : 0.0), 0.0}});
    }
  auto index = [&](int i, int j) { return static_cast<std::uint32_t>(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      mesh.triangles.push_back({index(i, j), index(i + 1, j), index(i + 1, j + 1)});
      mesh.triangles.push_back({index(i, j), index(i + 1, j + 1), index(i, j + 1)});
    }
  return mesh;
}

// The paper's hopper, made small enough for a test.
inline Settings small_hopper(int dimension) {
  Settings s;
  s.dimension = dimension;
  s.container = ContainerKind::hopper;
  if (dimension == 2) {
    s.hopper = {12.0, 6.0, 90.0, 30.0};
    s.count = 120;
    s.fill.rate = 30;
    s.fill.initial_speed = 3;
    s.fill.thickness = 3;
    s.fill.interval = 0.5;
    s.open = 8.0;
    s.stop = 16.0;
  } else {
    s.hopper = {8.0, 5.0, 90.0, 20.0};
    s.count = 300;
    s.fill.rate = 150;
    s.open = 6.0;
    s.stop = 18.0;
  }
  return s;
}

// A 2D flat-bottomed hopper of 10σ with an outlet of 1.6σ, discs of σ, clogs looked for after a
// quiet second. One disc rests on the base far from the outlet, so that the open hopper is not
// empty: the test places the others once the gate has gone.
inline Settings arch_hopper() {
  Settings s = scenes::small_hopper(2);
  s.fill.method = FillMethod::none;
  s.count = 0;
  s.hopper = {10.0, 1.6, 90.0, 20.0};
  s.sizes.polydispersity = 0.0;
  s.open = 0.01;
  s.stop = 100.0;
  s.clogging.enabled = true;
  s.clogging.quiet_time = 1.0;
  return s;
}

// The witness placed, the gate opened.
inline void open_with_witness(Simulation<2>& sim) {
  sim.add_particle({{4.0, 0.5}}, {}, 0.0, 1.0);
  sim.run_until(sim.settings().open + sim.settings().step);
}

// Two discs resting on the outlet's edges and on each other (centres at ±0.5, 0.4: each is 0.5
// from its edge and 1 from the other), a third on top: an arch that carries itself.
inline void place_arch(Simulation<2>& sim) {
  sim.add_particle({{-0.5, 0.4}}, {}, 0.0, 1.0);
  sim.add_particle({{0.5, 0.4}}, {}, 0.0, 1.0);
  sim.add_particle({{0.0, 0.4 + std::sqrt(0.75)}}, {}, 0.0, 1.0);
}

// A hopper packed with n particles on a lattice (spacing 1σ, so neighbours touch and the CI
// law's loads are about one weight per contact), sized for the benchmarks: the paper's 3D
// hopper for n = 8000 and, for larger n, D and height scaled with n^(1/3) at the same B.
// Particles start at rest and are added by the caller's code below (fill.method = none).
template <int D>
struct PackedHopper {
  Settings settings;
  std::vector<std::pair<Vec<D>, double>> particles;  // position, diameter
};

template <int D>
PackedHopper<D> packed_hopper(std::size_t n, double orifice = 9.0, int threads = 1) {
  PackedHopper<D> scene;
  Settings& s = scene.settings;
  s.dimension = D;
  s.container = ContainerKind::hopper;
  s.fill.method = FillMethod::none;
  s.count = 0;
  s.threads = threads;
  // Bed height about 2.5 D: n = (area/σ^(D−1)) · 2.5 D.
  const double width = D == 3 ? std::cbrt(n * 4.0 / (2.5 * std::numbers::pi)) : std::sqrt(n / 2.5);
  s.hopper = {std::max(width, orifice + 2.0), orifice, 90.0, 0.0};
  std::mt19937_64 random(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double half = 0.5 * s.hopper.diameter - 0.61;
  const int across = static_cast<int>(std::floor(2 * half)) + 1;
  double top = 0;
  for (int layer = 0; scene.particles.size() < n; ++layer)
    for (int a = 0; a < (D == 3 ? across : 1) && scene.particles.size() < n; ++a)
      for (int b = 0; b < across && scene.particles.size() < n; ++b) {
        Vec<D> x{};
        x[0] = -half + b;
        if constexpr (D == 3) x[1] = -half + a;
        x[D - 1] = 0.61 + layer;
        double lateral2 = 0;
        for (int k = 0; k < D - 1; ++k) lateral2 += x[k] * x[k];
        if (lateral2 > half * half) continue;
        scene.particles.push_back({x, 1.0 - 0.1 * unit(random)});
        top = x[D - 1];
      }
  s.hopper.height = top + 5.0;
  s.open = 0.0;  // discharging from the first step
  s.stop = 1e9;
  return scene;
}

template <int D>
void add_particles(Simulation<D>& sim, const PackedHopper<D>& scene) {
  for (const auto& [x, d] : scene.particles) sim.add_particle(x, Vec<D>{}, Spin<D>{}, d);
}

}  // namespace hopperdem::scenes
