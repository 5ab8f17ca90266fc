// hopperdem: the command line over the engine.
//   hopperdem run SCENARIO [--out DIR] [--set key.path=value]...
//   hopperdem check SCENARIO [--set ...]       validate and print the resolved settings
//   hopperdem settings                         reference of every setting (Markdown)
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <cstdio>
#include <iostream>

#include "hopperdem/io/errors.hpp"
#include "hopperdem/io/scenario.hpp"
#include "hopperdem/sim/run.hpp"

namespace {

// Exit codes: 0 finished, 1 bad input, 2 command-line usage (CLI11), 3 run failed, 4 output error.
constexpr int kBadInput = 1, kRunFailed = 3, kOutputFailed = 4;

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"hopperdem: discrete element simulation of filling and discharge of 2D and 3D hoppers"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("hopperdem ") + HOPPERDEM_VERSION);

  std::string scenario_file;
  std::string output_directory = "results";
  std::vector<std::string> overrides;

  CLI::App* run = app.add_subcommand("run", "run a scenario: fill, settle, discharge; write outputs to --out");
  run->add_option("scenario", scenario_file, "scenario file (TOML)")->required();
  run->add_option("--out,-o", output_directory, "output folder")->capture_default_str();
  run->add_option("--set", overrides, "override a setting: key.path=value (repeatable)");
  bool quiet = false;
  run->add_flag("--quiet,-q", quiet, "no progress line");

  CLI::App* check = app.add_subcommand("check", "validate a scenario and print the fully resolved settings");
  check->add_option("scenario", scenario_file, "scenario file (TOML)")->required();
  check->add_option("--set", overrides, "override a setting: key.path=value (repeatable)");

  app.add_subcommand("settings", "print the reference of every setting (Markdown)");

  CLI11_PARSE(app, argc, argv);

  try {
    if (app.got_subcommand("settings")) {
      std::cout << hopperdem::io::settings_reference_markdown();
      return 0;
    }
    const hopperdem::io::Scenario scenario = hopperdem::io::load_scenario(scenario_file, overrides);
    if (app.got_subcommand("check")) {
      std::cout << "# " << scenario_file << ": valid. Resolved settings (defaults included):\n\n"
                << hopperdem::io::resolved_as_toml(scenario)
                << fmt::format("\n# derived: contact cut-off {:.4g} sigma_ij; time-step limit {:.4g} ({})\n",
                               hopperdem::cutoff_ratio(scenario.settings.law), scenario.time_step_limit,
                               scenario.time_step_detail);
      return 0;
    }
    hopperdem::RunOptions options{output_directory, overrides, !quiet};
    const auto summary = hopperdem::run_scenario(scenario, options);
    std::cout << hopperdem::format_report(summary)
              << fmt::format("outputs          {}/ (summary.json, timeseries.csv, discharge.csv, particles.pvd)\n",
                             output_directory);
    return 0;
  } catch (const hopperdem::InputError& e) {
    std::cerr << "error: " << e.what() << '\n';
    return kBadInput;
  } catch (const hopperdem::SimulationError& e) {
    std::cerr << "\nerror: " << e.what() << '\n';
    return kRunFailed;
  } catch (const hopperdem::OutputError& e) {
    std::cerr << "error: " << e.what() << '\n';
    return kOutputFailed;
  }
}
