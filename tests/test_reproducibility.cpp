// Reproducibility: every output file is the same on 1, 2, 3 and 4 threads, and a run resumed
// from a checkpoint taken at any instant (filling with put-off particles, the fill's end,
// settling, the gate, discharge, snapshot and field-sampling steps, clogs) is byte for byte the
// run that never stopped, on any thread count.
#include <gtest/gtest.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

#include "hopperdem/io/checkpoint.hpp"
#include "hopperdem/session/scenario.hpp"
#include "hopperdem/session/run.hpp"
#include "test_files.hpp"

namespace hopperdem {
namespace {

namespace fs = std::filesystem;
using test_support::expect_same_run_outputs;
using test_support::own_test_directory;

// Small runs with every output on, each through every phase in a few thousand steps.
constexpr const char* kOutputs =
    "[measure]\nstatic_window = [-0.5, 0]\ndynamic_window = [0.5, 1.5]\n"
    "[output]\nsnapshot_interval = 1\nsnapshot_csv = true\ncontact_csv = true\ntimeseries_interval = 0.05\n";
struct Case {
  const char* name;
  std::string toml;
  const char* witness;  // a count in summary.json that shows the run did what it is here for
};
void PrintTo(const Case& c, std::ostream* out) { *out << c.name; }  // in test names, not its bytes
// In the fast suite: a 2D hopper filled faster than its slab takes it (particles put off), a 3D
// mesh hopper with a sliding gate, and a clogging run; in the validation label (ctest -L
// validation) an analytic 3D hopper and a mixture.
const Case kFast[] = {
    // a fill too fast for its slab: particles are put off, then placed
    {"Hopper2D",
     "[simulation]\ndimension = 2\nseed = 5\n[particles]\ncount = 90\npolydispersity = 0.1\n"
     "[hopper]\ndiameter = 10\norifice = 5\nheight = 24\n[time]\nopen = 5\nstop = 8\n"
     "[fill]\nrate = 90\ninitial_speed = 2\nthickness = 2\n" +
         std::string(kOutputs), "/particles/insertion_shortfall"},
    // a mesh pyramid whose gate slides out over 2 time units
    {"MeshSlidingGate",
     "[simulation]\ndimension = 3\nseed = 5\n[particles]\ncount = 150\n"
     "[container]\nkind = \"mesh\"\n[mesh]\nshape = \"pyramid\"\ngate_speed = 2\n"
     "[hopper]\ndiameter = 7\norifice = 4\nhalf_angle = 30\nheight = 14\n[time]\nopen = 3\nstop = 5\n"
     "[fill]\nrate = 150\ninitial_speed = 3\n" +
         std::string(kOutputs), "/particles/discharged"},
    // an outlet of 2.4 diameters that clogs at t = 6.7 (found at 8.3), is broken and flows again until t = 11
    {"Clogging2D",
     "[simulation]\ndimension = 2\nseed = 1\n[particles]\ncount = 60\npolydispersity = 0.1\n"
     "[hopper]\ndiameter = 8\norifice = 2.4\nheight = 30\n"
     "[contact]\nlaw = \"ci\"\nfriction = 0.6\nwall_friction = 0.3\n[contact.ci]\nexponent = 36\n"
     "cutoff = \"separation\"\ncutoff_separation = 1.2\n"
     "[time]\nstep = 0.0015\nopen = 6\nstop = 11\n"
     "[fill]\nrate = 40\ninitial_speed = 2\nfeed = true\n"
     "[clogging]\nenabled = true\nclogs = 3\n"
     "[measure]\nstatic_window = [-0.5, 0]\ndynamic_window = [0.5, 1.5]\n"
     "[output]\nsnapshot_interval = 5\nsnapshot_csv = true\ncontact_csv = true\ntimeseries_interval = 0.5\n",
     "/clogging/clogs"},
};
const Case kValidation[] = {
    {"Hopper3D",
     "[simulation]\ndimension = 3\nseed = 5\n[particles]\ncount = 150\n"
     "[hopper]\ndiameter = 7\norifice = 4\nheight = 14\n[time]\nopen = 3\nstop = 5\n"
     "[fill]\nrate = 150\ninitial_speed = 3\n" +
         std::string(kOutputs), "/particles/discharged"},
    {"Mixture2D",
     "[simulation]\ndimension = 2\nseed = 3\n[particles]\ncount = 120\ndistribution = \"discrete\"\n"
     "sizes = [1.0, 0.6]\nfractions = [0.5, 0.5]\n"
     "[hopper]\ndiameter = 10\norifice = 5\nheight = 24\n[time]\nstep = 0.0008\nopen = 5\nstop = 8\n"
     "[fill]\nrate = 80\ninitial_speed = 2\n" +
         std::string(kOutputs), "/particles/discharged"},
};

io::Scenario scenario_of(const Case& c, int threads) {
  return io::parse_scenario(c.toml, fmt::format("{}.toml", c.name), {fmt::format("simulation.threads={}", threads)});
}

RunOptions quiet_into(const fs::path& directory) {
  RunOptions options;
  options.output_directory = directory;
  options.progress = false;
  options.checkpoint.wall_seconds = 0;  // only the checkpoints the test asks for
  return options;
}

class Reproducible : public ::testing::TestWithParam<Case> {
protected:
  void SetUp() override { dir_ = own_test_directory(); }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_P(Reproducible, EveryOutputIsTheSameOnOneToFourThreads) {
  const Case& c = GetParam();
  run_scenario(scenario_of(c, 1), quiet_into(dir_ / "1"));
  for (int threads : {2, 3, 4}) {
    SCOPED_TRACE(fmt::format("{} threads", threads));
    run_scenario(scenario_of(c, threads), quiet_into(dir_ / std::to_string(threads)));
    expect_same_run_outputs(dir_ / "1", dir_ / std::to_string(threads), true);
  }
}

// A checkpoint every few steps through the whole run (the checkpointed run itself must not
// change), and a resume from each of many of them, on another thread count, to the end.
TEST_P(Reproducible, ResumedFromAnyInstantOnAnyThreadCountIsTheSameRun) {
  const Case& c = GetParam();
  const fs::path reference = dir_ / "uninterrupted";
  const auto summary = run_scenario(scenario_of(c, 1), quiet_into(reference));
  ASSERT_GT(summary.at(nlohmann::json::json_pointer(c.witness)).get<double>(), 0) << c.witness;

  const io::Scenario scenario = scenario_of(c, 2);
  const auto total = static_cast<std::uint64_t>(std::llround(scenario.settings.stop / scenario.settings.step));
  std::vector<fs::path> checkpoints;
  {
    RunSession session(scenario, quiet_into(dir_ / "checkpointed"));
    // Every 37th step (a stride that falls on every kind of step in turn), and every step
    // around the opening of the gate.
    const auto open = static_cast<std::uint64_t>(std::llround(scenario.settings.open / scenario.settings.step));
    for (std::uint64_t step = 1; session.advance(); ++step)
      if (step % 37 == 0 || (step + 3 >= open && step <= open + 3)) {
        checkpoints.push_back(dir_ / "checkpoints" / fmt::format("{:07}.bin", step));
        fs::create_directories(checkpoints.back().parent_path());
        session.checkpoint(checkpoints.back());
      }
    session.finish();
  }
  expect_same_run_outputs(reference, dir_ / "checkpointed", true);
  ASSERT_GT(checkpoints.size(), 20u) << "of " << total << " steps";

  // Resumed from about 20 of them spread over the run, on 1 to 3 threads in turn.
  const std::size_t stride = std::max<std::size_t>(1, checkpoints.size() / 20);
  for (std::size_t k = 0; k < checkpoints.size(); k += stride) {
    SCOPED_TRACE(checkpoints[k].filename().string());
    RunOptions options = quiet_into(dir_ / "resumed");
    options.threads = 1 + static_cast<int>(k / stride % 3);
    fs::remove_all(options.output_directory);
    const auto resumed =
        RunSession::restore(io::read_checkpoint(checkpoints[k]), checkpoints[k].string(), options).run();
    ASSERT_EQ(resumed["status"], "finished");
    // Outputs written before the checkpoint are in the first run's folder only.
    expect_same_run_outputs(reference, options.output_directory, false);
    if (HasFailure()) break;  // the first instant that differs says the most
  }
}

auto case_name = [](const auto& info) { return std::string(info.param.name); };
INSTANTIATE_TEST_SUITE_P(Fast, Reproducible, ::testing::ValuesIn(kFast), case_name);
INSTANTIATE_TEST_SUITE_P(Validation, Reproducible, ::testing::ValuesIn(kValidation), case_name);

}  // namespace
}  // namespace hopperdem
