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
};

template <int D>
nlohmann::ordered_json run_summary(const Settings& s, const Simulation<D>& sim, const RunMeasurements<D>& measurements,
                                   const SummaryContext& context);

}  // namespace hopperdem
