#pragma once
// What `hopperdem run` and `hopperdem resume` share: the progress, picture and checkpoint
// options, and the end of a run: its report and pictures, or how to go on after an interruption.
#include <nlohmann/json.hpp>
#include <string>

#include "command.hpp"
#include "hopperdem/session/run.hpp"

namespace hopperdem::app {

struct RunFlags {
  bool quiet = false, no_plot = false;
  std::string checkpoint_every;
};

// --quiet, --no-plot (with its help) and --checkpoint-every.
void add_run_flags(CLI::App* command, RunFlags& flags, const std::string& no_plot_help);

// The options the flags ask for; the run stops when a stop signal has come.
RunOptions run_options(const RunFlags& flags, const Context& context);

// Reports the run that ended with `summary` and draws its pictures; returns the exit code.
int finish_run(const nlohmann::ordered_json& summary, const RunOptions& options, const RunFlags& flags,
               const Context& context);

}  // namespace hopperdem::app
