// hopperdem resume RUN_DIR: go on with an interrupted run from its checkpoint.
#include <memory>
#include <string>

#include "run_and_resume.hpp"

namespace hopperdem::app {

Command declare_resume(CLI::App& app) {
  struct Options {
    std::string run_directory;
    RunFlags flags;
    int threads = 0;  // 0: the scenario's
    std::string precision;  // "": the checkpoint's
  };
  auto given = std::make_shared<Options>();
  CLI::App* resume = app.add_subcommand("resume", "go on with an interrupted run from RUN_DIR/checkpoint.bin");
  resume->add_option("run_directory", given->run_directory, "the interrupted run's output folder")->required();
  add_run_flags(resume, given->flags, "skip the pictures");
  resume
      ->add_option(
          "--threads", given->threads,
          "threads to go on with (default: the scenario's simulation.threads); the results are the same on any")
      ->check(CLI::Range(1, 1024));
  resume
      ->add_option("--precision", given->precision,
                   "the precision to go on in: a run resumes only in the one it started in (simulation.precision)")
      ->check(CLI::IsMember({"double", "mixed"}));
  auto resume_it = [given](const Context& context) {
    RunOptions options = run_options(given->flags, context);
    options.output_directory = given->run_directory;
    options.threads = given->threads;
    options.precision = given->precision;
    context.catch_stop_signals();
    return finish_run(resume_run(options), options, given->flags, context);
  };
  return {resume, resume_it, true};
}

}  // namespace hopperdem::app
