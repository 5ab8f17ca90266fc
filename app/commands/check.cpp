// hopperdem check SCENARIO [--set ...]: validate and print the resolved settings.
#include <fmt/format.h>

#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "command.hpp"
#include "hopperdem/session/scenario.hpp"
#include "hopperdem/session/memory.hpp"

namespace hopperdem::app {

Command declare_check(CLI::App& app) {
  struct Options {
    std::string scenario;
    std::vector<std::string> overrides;
  };
  auto given = std::make_shared<Options>();
  CLI::App* check = app.add_subcommand("check", "validate a scenario and print the fully resolved settings");
  check->add_option("scenario", given->scenario, "scenario file (TOML)")->required();
  check->add_option("--set", given->overrides, "override a setting: key.path=value (repeatable)");
  auto check_it = [given](const Context&) {
    const io::Scenario scenario = io::load_scenario(given->scenario, given->overrides);
    std::cout << "# " << given->scenario << ": valid. Resolved settings (defaults included):\n\n"
              << io::resolved_as_toml(scenario)
              << fmt::format(
                     "\n# derived: contact cut-off {:.4g} sigma_ij; time-step limit {:.4g} ({})\n"
                     "# memory: about {} (this machine has {})\n",
                     cutoff_ratio(scenario.settings.law), scenario.time_step_limit, scenario.time_step_detail,
                     scenario.memory.describe(), format_bytes(machine_memory()));
    return 0;
  };
  return {check, check_it, true};
}

}  // namespace hopperdem::app
