// hopperdem run SCENARIO [--out DIR] [--set key.path=value]... [--checkpoint-every X]
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "hopperdem/session/scenario.hpp"
#include "run_and_resume.hpp"

namespace hopperdem::app {

Command declare_run(CLI::App& app) {
  struct Options {
    std::string scenario, output_directory = "results";
    std::vector<std::string> overrides;
    RunFlags flags;
  };
  auto given = std::make_shared<Options>();
  CLI::App* run = app.add_subcommand("run", "run a scenario: fill, settle, discharge; write outputs to --out");
  run->add_option("scenario", given->scenario, "scenario file (TOML)")->required();
  run->add_option("--out,-o", given->output_directory, "output folder")->capture_default_str();
  run->add_option("--set", given->overrides, "override a setting: key.path=value (repeatable)");
  add_run_flags(run, given->flags, "skip the pictures (hopperdem plot makes them later)");
  auto run_it = [given](const Context& context) {
    RunOptions options = run_options(given->flags, context);
    const io::Scenario scenario = io::load_scenario(given->scenario, given->overrides);
    if (context.comm.rank() == 0) {
      if (options.progress) std::cerr << "run: " << scenario.cost.describe() << "\n";
      if (scenario.cost.past_a_day()) std::cerr << "warning: " << io::run_cost_warning(scenario) << "\n";
      for (const std::string& warning : scenario.warnings) std::cerr << "warning: " << warning << "\n";
    }
    options.output_directory = given->output_directory;
    options.overrides = given->overrides;
    context.catch_stop_signals();
    return finish_run(run_scenario(scenario, options), options, given->flags, context);
  };
  return {run, run_it, true};
}

}  // namespace hopperdem::app
