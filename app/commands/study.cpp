// hopperdem study clogging SCENARIO --orifice a,b,c [--clogs N]: avalanche statistics.
#include <memory>

#include "../clogging_study.hpp"
#include "child_run_options.hpp"
#include "command.hpp"

namespace hopperdem::app {

Command declare_study(CLI::App& app) {
  auto options = std::make_shared<ClogStudyOptions>();
  CLI::App* study = app.add_subcommand("study", "a study over several runs (clogging)");
  study->require_subcommand(1);
  CLI::App* clogging =
      study->add_subcommand("clogging",
                            "run a scenario at several small orifices until each has clogged --clogs times: avalanche "
                            "statistics, fits of the mean size against B/d, a picture");
  clogging->add_option("scenario", options->scenario, "scenario file (TOML)")->required();
  clogging->add_option("--orifice", options->orifices, "the orifices B, in sigma: a,b,c (two or more)")->required();
  clogging->add_option("--clogs", options->clogs, "clogs per orifice")->capture_default_str();
  add_child_run_options(clogging, options->overrides, options->output_directory, options->runs);
  return {study, [options](const Context& context) { return clogging_study(*options, context.self); }};
}

}  // namespace hopperdem::app
