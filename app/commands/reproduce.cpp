// hopperdem reproduce [--figure ID]...: the paper's figures with a report.
#include "../reproduce.hpp"

#include <memory>
#include <string>

#include "command.hpp"

namespace hopperdem::app {

Command declare_reproduce(CLI::App& app) {
  struct Options {
    ReproduceOptions reproduce;
    std::string output_directory = reproduce.output_directory.string();
  };
  auto given = std::make_shared<Options>();
  ReproduceOptions& parsed = given->reproduce;
  CLI::App* reproduce_command = app.add_subcommand("reproduce", "run the paper's experiments and write a report");
  reproduce_command->add_option("--figure", parsed.figures, "a figure to reproduce (repeatable; default all)");
  reproduce_command->add_option("--out,-o", given->output_directory, "output folder")->capture_default_str();
  reproduce_command->add_option("--jobs,-j", parsed.jobs, "runs side by side")->check(CLI::PositiveNumber);
  reproduce_command->add_option("--study", parsed.study, "a study instead of the figures: conventions");
  reproduce_command->add_flag("--reuse", parsed.reuse,
                              "keep finished runs already in the output folder and resume interrupted ones");
  reproduce_command->add_flag(
      "--no-plot", [&parsed](std::int64_t) { parsed.plots = false; }, "skip the pictures");
  auto reproduce_it = [given](const Context& context) {
    ReproduceOptions options = given->reproduce;
    // A study's default folder is named after it.
    const bool default_folder = given->output_directory == options.output_directory.string();
    options.output_directory =
        default_folder && !options.study.empty() ? "results/" + options.study : given->output_directory;
    return reproduce(options, context.self);
  };
  return {reproduce_command, reproduce_it};
}

}  // namespace hopperdem::app
