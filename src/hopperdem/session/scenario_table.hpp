#pragma once
// A scenario from a TOML table already in memory (the Python module's dictionaries), checked
// as a file is: the same rules and messages, naming `source` where a file names its line.
#include <filesystem>
#include <string>
#include <toml++/toml.h>
#include <vector>

#include "hopperdem/session/scenario.hpp"

namespace hopperdem::io {

Scenario scenario_from_table(toml::table root, const std::string& source, const std::vector<std::string>& overrides = {},
                             const std::filesystem::path& base_directory = ".",
                             const std::vector<std::string>& override_names = {});

}  // namespace hopperdem::io
