#pragma once
// The subcommands of `hopperdem`, one file each. Each adds its subcommand and options to the
// command line and returns what runs it; main() parses, runs the one given and turns the
// errors into exit codes.
#include <CLI/CLI.hpp>
#include <filesystem>
#include <functional>
#include <vector>

#include "hopperdem/parallel/communicator.hpp"

namespace hopperdem::app {

// Exit codes: 0 finished, 1 bad input, 2 command-line usage (CLI11), 3 run failed, 4 output error,
// 128 + the signal for a run interrupted by SIGINT or SIGTERM (130, 143), as shells report it.
constexpr int kBadInput = 1, kRunFailed = 3, kOutputFailed = 4;

// What a command runs with.
struct Context {
  std::filesystem::path self;     // this executable: child runs start it again
  std::filesystem::path project;  // the folder holding examples/ and scripts/
  const Communicator& comm;
  // From this call on, the first SIGINT or SIGTERM asks the run to stop at the end of its step
  // and a second exits at once; main() owns the handler.
  void (*catch_stop_signals)();
  int (*stop_signal)();  // the signal that asked to stop, 0 while none has
};

struct Command {
  CLI::App* subcommand;
  std::function<int(const Context&)> run;  // once parsed, when `subcommand` is the one given
  bool under_mpirun = false;               // available to the ranks of an mpirun
};

Command declare_run(CLI::App& app);
Command declare_resume(CLI::App& app);
Command declare_check(CLI::App& app);
Command declare_shape(CLI::App& app);
Command declare_settings(CLI::App& app);
Command declare_plot(CLI::App& app);
Command declare_reproduce(CLI::App& app);
Command declare_sweep(CLI::App& app);
Command declare_study(CLI::App& app);

// Every subcommand, in the order `hopperdem --help` lists them.
std::vector<Command> declare_commands(CLI::App& app);

}  // namespace hopperdem::app
