#pragma once
// The options of a command that runs a scenario as several child runs (sweep, study clogging).
#include <CLI/CLI.hpp>
#include <filesystem>
#include <string>
#include <vector>

#include "../child_runs.hpp"

namespace hopperdem::app {

void add_child_run_options(CLI::App* command, std::vector<std::string>& overrides, std::filesystem::path& out,
                           ChildRunOptions& runs);

}  // namespace hopperdem::app
