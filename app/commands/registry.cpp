#include "command.hpp"

namespace hopperdem::app {

std::vector<Command> declare_commands(CLI::App& app) {
  // A braced list is evaluated left to right: the subcommands are added in this order.
  return {declare_run(app),  declare_resume(app),    declare_check(app), declare_shape(app), declare_settings(app),
          declare_plot(app), declare_reproduce(app), declare_sweep(app), declare_study(app)};
}

}  // namespace hopperdem::app
