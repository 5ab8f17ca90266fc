// Whole-run benchmarks: a packed hopper discharging, from the scenes the tests use. Each
// reports particle-steps per second, the share of each stage of the step, list rebuilds,
// contacts per particle and the peak memory per particle. Run one at a time
// (--benchmark_filter) for memory figures: the peak is the process's.
//
// Every size is timed over the same steps after the same start-up: the lattice collapses as
// it falls, so its contacts, and the cost of a step, depend on the time since release; a
// window of other steps at each size would compare other beds.
constexpr int kStartSteps = 200, kTimedSteps = 200;
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include "scenes.hpp"

namespace hopperdem {
namespace {

double peak_resident_bytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss * 1024.0;
}

template <int D>
void BM_Hopper(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  auto scene = scenes::packed_hopper<D>(n, D == 3 ? 9.0 : 10.0, threads);
  scene.settings.precision = state.range(2) ? Precision::mixed : Precision::full_double;
  for (auto _ : state) {
    state.PauseTiming();
    Simulation<D> sim(scene.settings);
    scenes::add_particles(sim, scene);
    for (int k = 0; k < kStartSteps; ++k) sim.step();  // start-up outside the timing
    const StageTimes before = sim.stage_times();
    const auto particle_steps = sim.particle_steps();
    const auto rebuilds = sim.neighbors().rebuilds();
    state.ResumeTiming();
    for (int k = 0; k < kTimedSteps; ++k) sim.step();
    state.PauseTiming();
    const StageTimes& after = sim.stage_times();
    const double total = (after.pair_forces - before.pair_forces) + (after.wall_forces - before.wall_forces) +
                         (after.neighbors - before.neighbors) + (after.integration - before.integration) +
                         (after.bookkeeping - before.bookkeeping);
    state.counters["particle_steps_per_second"] = benchmark::Counter(
        static_cast<double>(sim.particle_steps() - particle_steps), benchmark::Counter::kIsRate);
    state.counters["pair_share"] = (after.pair_forces - before.pair_forces) / total;
    state.counters["wall_share"] = (after.wall_forces - before.wall_forces) / total;
    state.counters["neighbor_share"] = (after.neighbors - before.neighbors) / total;
    state.counters["integration_share"] = (after.integration - before.integration) / total;
    state.counters["bookkeeping_share"] = (after.bookkeeping - before.bookkeeping) / total;
    state.counters["rebuilds"] = static_cast<double>(sim.neighbors().rebuilds() - rebuilds);
    state.counters["contacts_per_particle"] =
        static_cast<double>(sim.counters().contacts) / static_cast<double>(sim.particles().size());
    state.counters["pairs_per_particle"] =
        static_cast<double>(sim.neighbors().pairs().size()) / static_cast<double>(sim.particles().size());
    state.counters["bytes_per_particle"] = peak_resident_bytes() / static_cast<double>(n);
    state.ResumeTiming();
  }
}
// (particles, threads, precision: 0 double, 1 mixed)
BENCHMARK_TEMPLATE(BM_Hopper, 3)
    ->ArgsProduct({{8000, 100000}, {1, 2}, {0, 1}})
    ->Args({300000, 1, 0})
    ->ArgsProduct({{1000000}, {1, 2}, {0, 1}})
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();
BENCHMARK_TEMPLATE(BM_Hopper, 2)->ArgsProduct({{100000}, {1, 2}, {0}})->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

}  // namespace
}  // namespace hopperdem

BENCHMARK_MAIN();
