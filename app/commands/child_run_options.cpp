#include "child_run_options.hpp"

namespace hopperdem::app {

void add_child_run_options(CLI::App* command, std::vector<std::string>& overrides, std::filesystem::path& out,
                           ChildRunOptions& runs) {
  command->add_option("--set", overrides, "override a setting for every run: key.path=value (repeatable)");
  // Through a string: the help shows the default folder as typed, not as a quoted path.
  command
      ->add_option_function<std::string>(
          "--out,-o", [&out](const std::string& folder) { out = folder; }, "output folder")
      ->default_str(out.string());
  command->add_option("--jobs,-j", runs.jobs, "runs side by side")->check(CLI::PositiveNumber);
  command->add_flag("--reuse", runs.reuse,
                    "keep finished runs already in the output folder and resume interrupted ones");
  command->add_flag(
      "--no-plot", [&runs](std::int64_t) { runs.plots = false; }, "skip each run's pictures");
}

}  // namespace hopperdem::app
