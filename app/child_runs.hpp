#pragma once
// Child runs: scenarios run as `hopperdem run` processes side by side, each in its own folder
// with its log beside it, kept or resumed from an earlier invocation with --reuse. What
// `hopperdem sweep` and `hopperdem reproduce` both run their grids with.
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace hopperdem::app {

struct RunSpec {
  std::string name;                    // its folder's name
  std::filesystem::path scenario;      // the scenario file (relative: to the runner's scenario folder)
  std::vector<std::string> overrides;  // --set key=value
};

struct Job {
  RunSpec spec;
  std::filesystem::path directory;
};

struct ChildRunOptions {
  int jobs = 1;
  bool reuse = false;  // keep finished runs, resume interrupted ones
  bool plots = true;
};

// Runs the jobs, at most options.jobs at a time, sharing the cores between them; prints a
// line as each starts and ends.
void run_all(const std::vector<Job>& jobs, const ChildRunOptions& options, const std::filesystem::path& self,
             const std::filesystem::path& scenario_directory);

// The summaries of the jobs that finished (an interrupted run's measurements are partial), by name.
using Summaries = std::map<std::string, nlohmann::json>;
Summaries load_summaries(const std::vector<Job>& jobs);

// summary[k1][k2]... for the dotted path, when the run finished and the value is a number.
std::optional<double> number(const Summaries& s, const std::string& run, const std::string& path);

// Beverloo × Rose & Tanaka with the run's overlap-corrected solid fraction in the region (SPEC
// §6, the paper's choice), from the summary's measurements and constants.
std::optional<double> beverloo(const Summaries& s, const std::string& run);

}  // namespace hopperdem::app
