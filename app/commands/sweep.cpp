// hopperdem sweep SCENARIO --vary KEY=SPEC...: a grid of runs, sweep.csv, fits, pictures.
#include "../sweep.hpp"

#include <memory>

#include "child_run_options.hpp"
#include "command.hpp"

namespace hopperdem::app {

Command declare_sweep(CLI::App& app) {
  auto options = std::make_shared<SweepOptions>();
  CLI::App* sweep_command =
      app.add_subcommand("sweep", "run a scenario over a grid of settings: sweep.csv, fits, pictures");
  sweep_command->add_option("scenario", options->scenario, "scenario file (TOML)")->required();
  sweep_command
      ->add_option("--vary", options->vary,
                   "a setting and its values: KEY=start:stop:step (stop included) or KEY=a,b,c (repeatable: the grid)")
      ->required();
  add_child_run_options(sweep_command, options->overrides, options->output_directory, options->runs);
  return {sweep_command, [options](const Context& context) { return sweep(*options, context.self); }};
}

}  // namespace hopperdem::app
