#pragma once
// `hopperdem study clogging SCENARIO --orifice 3.5,4,4.5 [--clogs 200]`: the scenario run at each
// orifice with clogging.enabled, each a child run (child_runs.hpp) in OUT/runs/orifice-B, until
// it has seen the clogs asked for; then clogging.csv (one row per orifice: the avalanche sizes'
// statistics and exponential tail), clogging.json (with the mean size against B/d fitted as a
// power-law divergence and as an exponential growth, measure/clogging.hpp) and clogging.png
// (scripts/plot_clogging.py).
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "child_runs.hpp"

namespace hopperdem::app {

struct ClogStudyOptions {
  std::filesystem::path scenario;
  std::string orifices;                // --orifice a,b,c
  int clogs = 200;                     // per orifice
  std::vector<std::string> overrides;  // --set, for every run
  std::filesystem::path output_directory = "results/clogging";
  ChildRunOptions runs;
};

// The orifices of "a,b,c" (positive numbers, two or more, each once); throws InputError naming
// the argument and what is allowed.
std::vector<double> parse_orifices(const std::string& text);

// clogging.json's contents from the runs' summaries (by job, in orifice order).
nlohmann::ordered_json clogging_report(const std::vector<Job>& jobs, const Summaries& s, int clogs_asked);

// Returns the exit code: 0 when every run finished with the clogs asked for, 3 otherwise.
int clogging_study(const ClogStudyOptions& options, const std::filesystem::path& self);

}  // namespace hopperdem::app
