#include "run_and_resume.hpp"

#include <fmt/format.h>

#include <csignal>
#include <iostream>
#include <regex>

#include "../reproduce.hpp"
#include "hopperdem/errors.hpp"

namespace hopperdem::app {

namespace {

// --checkpoint-every: a simulated time ("5", "0.5") or a wall-clock time ("30s", "10m", "2h");
// "0" or "off": only on interruption.
CheckpointPolicy parse_checkpoint_every(const std::string& text) {
  CheckpointPolicy policy;
  if (text.empty()) return policy;
  if (text == "off" || text == "0") return {0, 0};
  std::smatch match;
  if (!std::regex_match(text, match, std::regex(R"(([0-9]*\.?[0-9]+([eE][-+]?[0-9]+)?)\s*(s|m|h)?)")))
    throw InputError(
        fmt::format("--checkpoint-every '{}': give a simulated time (5, 0.5) or a wall-clock "
                    "time (30s, 10m, 2h), or off",
                    text));
  const double value = std::stod(match[1]);
  if (!match[3].matched) return {value, 0};
  const double unit = match[3] == "s" ? 1 : match[3] == "m" ? 60 : 3600;
  return {0, value * unit};
}

}  // namespace

void add_run_flags(CLI::App* command, RunFlags& flags, const std::string& no_plot_help) {
  command->add_flag("--quiet,-q", flags.quiet, "no progress line");
  command->add_flag("--no-plot", flags.no_plot, no_plot_help);
  command->add_option("--checkpoint-every", flags.checkpoint_every,
                      "write RUN_DIR/checkpoint.bin every simulated time (5) or wall-clock time (30s, 10m, 2h); "
                      "off: only on SIGINT/SIGTERM (default 10m)");
}

RunOptions run_options(const RunFlags& flags, const Context& context) {
  RunOptions options;
  options.checkpoint = parse_checkpoint_every(flags.checkpoint_every);
  options.progress = !flags.quiet && context.comm.rank() == 0;
  options.interrupted = [stop_signal = context.stop_signal] { return stop_signal() != 0; };
  return options;
}

int finish_run(const nlohmann::ordered_json& summary, const RunOptions& options, const RunFlags& flags,
               const Context& context) {
  const std::string folder = options.output_directory.string();
  const int stop_signal = context.stop_signal();
  if (summary["status"] == "interrupted") {
    if (context.comm.rank() == 0)
      std::cerr << fmt::format(
          "\ninterrupted by {} at t = {:.4f}: checkpoint and outputs so far written; go on with\n"
          "  hopperdem resume {}\n",
          stop_signal == SIGTERM ? "SIGTERM" : "SIGINT", summary["checkpoint"]["time"].get<double>(), folder);
    return 128 + (stop_signal ? stop_signal : SIGINT);
  }
  std::cout << format_report(summary)
            << fmt::format("outputs          {}/ (summary.json, run.log, timeseries.csv, discharge.csv, particles.pvd)\n",
                           folder);
  if (!flags.no_plot && context.comm.rank() == 0) {
    std::string message;
    if (plot_run(context.project, folder, &message))
      std::cout << fmt::format("pictures         {}/plots/\n", folder);
    else
      std::cerr << "warning: " << message << '\n';
  }
  return 0;
}

}  // namespace hopperdem::app
