#pragma once
// `hopperdem reproduce`: runs the paper's experiments (examples/paper/), each as a child
// `hopperdem run`, side by side up to --jobs, and writes report.md, report.html and
// report.json with, per figure, the pictures and a table: quantity, paper, ours, tolerance,
// verdict. `--study conventions` runs the sensitivity study of SPEC's conventions instead.
#include <filesystem>
#include <string>
#include <vector>

#include "child_runs.hpp"

namespace hopperdem::app {

struct ReproduceOptions {
  std::vector<std::string> figures;  // empty: all
  std::filesystem::path output_directory = "results/reproduce";
  int jobs = 1;
  bool reuse = false;   // keep finished runs found in the output folder
  bool plots = true;
  std::string study;    // "" or "conventions"
  ChildRunOptions children() const { return {jobs, reuse, plots}; }
};

// Returns the process exit code: 0 when every run finished (verdicts may still fail).
int reproduce(const ReproduceOptions& options, const std::filesystem::path& self);

// Runs scripts/SCRIPT on a folder with Debian's python3, its output into FOLDER/plot.log;
// returns false (with a message) if it could not.
bool run_plot_script(const std::filesystem::path& project, const std::string& script,
                     const std::filesystem::path& directory, std::string* message);

// Runs scripts/plot_run.py on a run folder; returns false (with a message) if it could not.
bool plot_run(const std::filesystem::path& project, const std::filesystem::path& run_directory,
              std::string* message);

// The folder holding examples/ and scripts/ (next to the build folder, or the source tree).
std::filesystem::path project_directory(const std::filesystem::path& self);

}  // namespace hopperdem::app
