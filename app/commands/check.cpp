// hopperdem check SCENARIO [--set ...]: validate and print the resolved settings.
#include <fmt/format.h>

#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "command.hpp"
#include "hopperdem/session/units.hpp"
#include "hopperdem/session/scenario.hpp"
#include "hopperdem/session/memory.hpp"
#include "hopperdem/sim/time_step.hpp"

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
                     scenario.memory.describe(), format_bytes(machine_memory()))
              << "# run: " << scenario.cost.describe() << " at this machine's speed\n";
    if (scenario.cost.past_a_day()) std::cout << "# warning: " << io::run_cost_warning(scenario) << "\n";
    for (const std::string& warning : scenario.warnings) std::cout << "# warning: " << warning << "\n";
    if (const PhysicalUnits& u = scenario.settings.units; u.given()) {
      std::cout << fmt::format("# units: {} (sigma = {:g} m, m = {:.4g} kg, sqrt(sigma/g) = {:.4g} s, mg = {:.4g} N, "
                               "mg/sigma^2 = {:.4g} Pa); in SI:\n",
                               scenario.si_input ? "written in SI, resolved above to reduced units"
                                                 : "reduced, with SI scales for the outputs",
                               u.diameter, u.mass(), u.time(), u.force(), u.stress());
      const auto& registry = io::setting_registry();  // the order of scenario.resolved
      for (std::size_t k = 0; k < scenario.resolved.size(); ++k) {
        const auto unit = si_unit(registry[k].unit, u);
        if (const auto* x = std::get_if<double>(&scenario.resolved[k].second); unit && x)
          std::cout << fmt::format("#   {} = {:.6g} {}\n", scenario.resolved[k].first, *x * unit->per_reduced, unit->name);
      }
    }
    if (!std::holds_alternative<NoCohesion>(scenario.settings.cohesion)) {
      const BondNumbers bo = bond_numbers(scenario.settings);
      std::cout << fmt::format("# cohesion: {}, Bond number Bo = F_max/(m g) {:.4g} for a pair of the mean diameter "
                               "({:.3g} sigma), {:.4g} on a wall\n",
                               std::visit([](const auto& m) { return std::string(m.name); }, scenario.settings.cohesion),
                               bo.pair, bo.diameter, bo.wall);
    }
    return 0;
  };
  return {check, check_it, true};
}

}  // namespace hopperdem::app
