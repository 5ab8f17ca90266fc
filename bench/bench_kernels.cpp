// Micro-benchmarks: the contact kernel for each normal law (and the linear tangential model), and the neighbour-list rebuild.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "hopperdem/contact/contact_force.hpp"
#include "hopperdem/neighbor/neighbor_list.hpp"
#include "scenes.hpp"

namespace hopperdem {
namespace {

// One contact at a time over a spread of overlaps and velocities (SPEC §3): the arithmetic
// of the hot loop without memory traffic.
template <class Law, class Tangential>
void BM_ContactKernel(benchmark::State& state, Law law, Tangential tangential) {
  std::mt19937_64 random(1);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<ContactGeometry<3>> contacts;
  for (int k = 0; k < 1024; ++k) {
    const double r = 0.93 + 0.06 * unit(random);
    contacts.push_back({Vec3{{0, 0, 1}}, r, 1.0 / r, {0.95, 0.2375}, law.cutoff_ratio() * 0.95, 0.4,
                        Vec3{{0.1 * unit(random), 0.1 * unit(random), 0.05 * unit(random)}}});
  }
  std::vector<Vec3> history(contacts.size());
  ContactCounters counters;
  const MaterialPair material;
  for (auto _ : state)
    for (std::size_t k = 0; k < contacts.size(); ++k) {
      auto f = contact_force(law, tangential, contacts[k], history[k], material, 1e-3, counters);
      benchmark::DoNotOptimize(f);
    }
  state.SetItemsProcessed(state.iterations() * contacts.size());
}
BENCHMARK_CAPTURE(BM_ContactKernel, hertz, HertzLaw{}, MindlinTangential{});
BENCHMARK_CAPTURE(BM_ContactKernel, ci_n36, ContinuousLaw{36, 1.2}, MindlinTangential{});
BENCHMARK_CAPTURE(BM_ContactKernel, ci_n144, ContinuousLaw{144, 1.2}, MindlinTangential{});
BENCHMARK_CAPTURE(BM_ContactKernel, hooke, HookeLaw{}, MindlinTangential{});
BENCHMARK_CAPTURE(BM_ContactKernel, hooke_linear, HookeLaw{}, LinearTangential{});

// A full rebuild of the pair list for a packed 3D hopper (binning, search, history merge).
void BM_NeighborRebuild(benchmark::State& state) {
  const auto scene = scenes::packed_hopper<3>(static_cast<std::size_t>(state.range(0)));
  Simulation<3> sim(scene.settings);
  scenes::add_particles(sim, scene);
  NeighborList<3> list;
  const Container<3>& c = sim.container();
  list.configure(c.lower - Vec3{{1, 1, 5}}, c.upper + Vec3{{1, 1, 5}}, 1.2, 0.3);
  for (auto _ : state) {
    list.invalidate();
    list.update(sim.particles(), 1.2, static_cast<int>(state.range(1)));
  }
  state.SetItemsProcessed(state.iterations() * sim.particles().size());
  state.counters["pairs"] = static_cast<double>(list.pairs().size());
}
BENCHMARK(BM_NeighborRebuild)->Args({8000, 1})->Args({100000, 1})->Args({100000, 2})->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace hopperdem

BENCHMARK_MAIN();
