#pragma once
// summary.json: what a run measured, built from the simulation and its measurements.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "hopperdem/measure/run_measurements.hpp"
#include "hopperdem/sim/simulation.hpp"

namespace hopperdem {

// What the summary says of the session rather than the simulation.
struct SummaryContext {
  std::string status;                 // "running", "finished", "interrupted"
  std::filesystem::path directory;    // the output folder (the resume command names it)
  std::vector<double> resumed_at;     // simulated times this run was resumed at
  double wall_seconds = 0;            // wall-clock time of every session so far
  std::vector<std::string> input_warnings;  // the scenario's (io::Scenario::warnings)
};

// The free-flowing critical outlet ratio B/d above which grains no longer clog (the mean
// avalanche's divergence): 3D spheres R_c ≈ 4.94 (Zuriguel, Garcimartín, Maza, Pugnaloni &
// Pastor, PRE 71, 051303, 2005); 2D discs R_c ≈ 4 (To, Lai & Pak, PRL 86, 71, 2001; Janda,
// Zuriguel, Garcimartín, Pugnaloni & Maza, EPL 84, 44002, 2008). An arch over a wider outlet is
// a cohesive one.
double free_flowing_critical_ratio(int dimension);

// summary.json's "arch" block: the arch that stopped an ordinary run's flow, its span and crown,
// B/d and whether it is cohesive (B/d above the free-flowing critical ratio).
nlohmann::ordered_json arch_summary(const ArchEvent& arch, const Settings& s);
// The event back from its block (a checkpoint's carried state): every number as saved.
ArchEvent arch_from_summary(const nlohmann::ordered_json& block);

template <int D>
nlohmann::ordered_json run_summary(const Settings& s, const Simulation<D>& sim, const RunMeasurements<D>& measurements,
                                   const SummaryContext& context);

}  // namespace hopperdem
