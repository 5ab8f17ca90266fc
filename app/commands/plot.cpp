// hopperdem plot RUN_DIR: the pictures of a finished run (`run` draws them too at its end).
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "../reproduce.hpp"
#include "command.hpp"

namespace hopperdem::app {

Command declare_plot(CLI::App& app) {
  auto run_directory = std::make_shared<std::string>();
  CLI::App* plot = app.add_subcommand("plot", "draw the pictures of a finished run into RUN_DIR/plots/");
  plot->add_option("run_directory", *run_directory, "a run's output folder")->required();
  auto plot_it = [run_directory](const Context& context) {
    const std::filesystem::path folder = *run_directory;
    if (!std::filesystem::exists(folder / "summary.json")) {
      std::cerr << "error: '" << *run_directory << "' holds no finished run (no summary.json)\n";
      return kBadInput;
    }
    if (std::string message; !plot_run(context.project, folder, &message)) {
      std::cerr << "error: " << message << '\n';
      return kOutputFailed;
    }
    std::cout << "pictures in " << (folder / "plots").string() << "/\n";
    return 0;
  };
  return {plot, plot_it, true};
}

}  // namespace hopperdem::app
