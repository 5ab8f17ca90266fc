// hopperdem settings: the reference of every setting (Markdown).
#include <iostream>

#include "command.hpp"
#include "hopperdem/session/scenario.hpp"

namespace hopperdem::app {

Command declare_settings(CLI::App& app) {
  CLI::App* settings = app.add_subcommand("settings", "print the reference of every setting (Markdown)");
  auto print_reference = [](const Context&) {
    std::cout << io::settings_reference_markdown();
    return 0;
  };
  return {settings, print_reference, true};
}

}  // namespace hopperdem::app
