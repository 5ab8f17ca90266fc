// Micro-benchmarks: the contact kernel for each normal law (and the linear tangential model), and the neighbour-list rebuild.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "hopperdem/contact/contact_force.hpp"
#include "hopperdem/contact/pair_kernel.hpp"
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

// The whole particle–particle pass (pair_kernel.hpp) over a settled 3D hopper's contact list, on
// one thread, in double and in mixed precision (simulation.precision): the rows packed, the
// contacts found, the histories updated, the forces added; SPEC's model (CI n = 36, Mindlin).
void BM_PairPass(benchmark::State& state, Precision precision) {
  auto scene = scenes::packed_hopper<3>(static_cast<std::size_t>(state.range(0)));
  scene.settings.open = 1e9;  // the gate shut: a settling bed, its contacts made
  Simulation<3> sim(scene.settings);
  scenes::add_particles(sim, scene);
  for (int step = 0; step < 400; ++step) sim.step();
  const Particles<3>& p = sim.particles();
  const NeighborList<3>& list = sim.neighbors();
  std::vector<Vec3> history = list.contact_history(), force(p.size()), torque(p.size());
  std::vector<ParticleRows> rows(p.size());
  ContactCounters counters;
  const Settings& s = scene.settings;
  const PairPass<3> pass{rows.data(), list.contact_pairs().data(), history.data(), nullptr, nullptr, 0,
                         list.contact_pairs().size(), p.size(), s.law, s.tangential, s.rolling, s.cohesion,
                         s.particle_pair, s.conventions, cutoff_ratio(s.law), s.step,
                         ForceSink<3>{force.data(), torque.data()}, &counters};
  for (auto _ : state) {
    pack_rows(p, 0, p.size(), rows.data());
    if (precision == Precision::mixed) mixed_pair_pass(pass);
    else vector_pair_pass(pass);
    benchmark::DoNotOptimize(force.data());
  }
  state.SetItemsProcessed(state.iterations() * p.size());  // particle-steps of the pass
  // The least traffic a pass can make, as bytes_per_second: each entry's indices and δ_t (read
  // and written), each particle's state read into its row, the row written and read, its force
  // and torque read and written.
  const double per_entry = sizeof(PairIndices) + 2 * sizeof(Vec3);
  const double per_particle = 4 * sizeof(Vec3) + 2 * sizeof(double) + 2 * sizeof(ParticleRows) + 4 * sizeof(Vec3);
  state.SetBytesProcessed(static_cast<std::int64_t>(
      static_cast<double>(state.iterations()) *
      (per_entry * static_cast<double>(list.contact_pairs().size()) + per_particle * static_cast<double>(p.size()))));
  state.counters["entries"] = static_cast<double>(list.contact_pairs().size());
  state.counters["contacts"] = static_cast<double>(counters.contacts) / static_cast<double>(state.iterations());
}
BENCHMARK_CAPTURE(BM_PairPass, double, Precision::full_double)->Arg(8000)->Arg(100000)->Arg(1000000);
BENCHMARK_CAPTURE(BM_PairPass, mixed, Precision::mixed)->Arg(8000)->Arg(100000)->Arg(1000000);

// This machine's streaming bandwidth on one thread (STREAM's triad, a = b + s c, over arrays
// far beyond the caches; 24 bytes an element, as STREAM counts): what the pair pass's
// bytes_per_second is set against.
void BM_StreamTriad(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  std::vector<double> a(n, 0.0), b(n, 1.0), c(n, 2.0);
  for (auto _ : state) {
    for (std::size_t i = 0; i < n; ++i) a[i] = b[i] + 3.0 * c[i];
    benchmark::DoNotOptimize(a.data());
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * 3 * sizeof(double) * n));
}
BENCHMARK(BM_StreamTriad)->Arg(1 << 24)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace hopperdem

BENCHMARK_MAIN();
