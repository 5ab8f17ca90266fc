// The arch found in any run (issue 28): an ordinary run (clogging disabled) whose flow arrests
// over an arch records it (summary.json's "arch": span, crown, B/d, cohesive) and ends unless
// discharge.stop_on_arch = false; a run that drains has no arch block; a checkpoint before the
// arch, or after it in a run that goes on, resumes to the same summary.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <functional>

#include "hopperdem/session/run.hpp"
#include "hopperdem/session/run_summary.hpp"
#include "hopperdem/session/scenario.hpp"
#include "scenes.hpp"
#include "test_files.hpp"

namespace hopperdem {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;
using test_support::own_test_directory;
using test_support::read_file;

// The clogging example (a narrow 2D flat-bottomed hopper, 150 discs) as an ordinary run: filled
// without the feed, opened at t = 10, at the given outlet.
io::Scenario clogging_example(double orifice, std::vector<std::string> more = {}) {
  std::vector<std::string> overrides = {fmt::format("hopper.orifice={}", orifice),
                                        "clogging.enabled=false",
                                        "clogging.clogs=0",
                                        "fill.feed=false",
                                        "time.open=10",
                                        "time.stop=40",
                                        "simulation.threads=1",
                                        "output.snapshot_interval=0"};
  overrides.insert(overrides.end(), more.begin(), more.end());
  return io::load_scenario(fs::path(HOPPERDEM_EXAMPLES) / "clogging" / "hopper-2d.toml", overrides);
}

RunOptions options_in(const fs::path& directory) {
  RunOptions options;
  options.output_directory = directory;
  options.progress = false;
  return options;
}

json summary_in(const fs::path& directory) { return json::parse(read_file(directory / "summary.json")); }

class ArchRun : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = own_test_directory();
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST(Arch, AHandPlacedArchInAnOrdinaryRunIsRecordedAndEndsIt) {
  Settings s = scenes::arch_hopper();  // B = 1.6σ
  s.clogging.enabled = false;
  Simulation<2> sim(s);
  scenes::open_with_witness(sim);
  scenes::place_arch(sim);
  sim.run_until(s.open + 0.9);
  EXPECT_FALSE(sim.arch()) << "found before the quiet time";
  sim.run_until(s.stop);
  ASSERT_TRUE(sim.arch());
  const ArchEvent& arch = *sim.arch();
  EXPECT_NEAR(arch.found, s.open + s.clogging.quiet_time, 0.05 + 2 * s.step);
  EXPECT_NEAR(arch.flow_stopped, s.open, s.step);  // nothing ever left
  EXPECT_EQ(arch.remaining, 4u);
  // The two discs on the edges are the lowest over every column; the one on top is carried.
  ASSERT_EQ(arch.shape.particles.size(), 2u);
  EXPECT_EQ(arch.shape.particles[0], 1u);
  EXPECT_EQ(arch.shape.particles[1], 2u);
  EXPECT_NEAR(arch.shape.span, 2.0, 0.05);  // centres at ±0.5, edge to edge
  EXPECT_NEAR(arch.shape.height, 0.4, 0.05);
  EXPECT_EQ(sim.phase(), Phase::done);
  EXPECT_LT(sim.time(), arch.found + 2 * s.step) << "the run goes on after the arch";
  EXPECT_TRUE(sim.clogs().empty());
  EXPECT_EQ(sim.particles().size(), 4u) << "nothing moved: that is the clogging study's";
}

TEST(Arch, WithStopOnArchOffTheRunGoesOnToItsStop) {
  Settings s = scenes::arch_hopper();
  s.clogging.enabled = false;
  s.stop_on_arch = false;
  s.stop = 3.0;
  Simulation<2> sim(s);
  scenes::open_with_witness(sim);
  scenes::place_arch(sim);
  sim.run_until(s.stop);
  ASSERT_TRUE(sim.arch());
  EXPECT_NEAR(sim.time(), s.stop, s.step);
  EXPECT_EQ(sim.phase(), Phase::done);
}

TEST_F(ArchRun, AFreeFlowingHopperClogsAtASmallOutletAndTheSummaryHasTheArch) {
  const io::Scenario scenario = clogging_example(1.75);
  const json returned = run_scenario(scenario, options_in(dir_));
  const json summary = summary_in(dir_);
  EXPECT_EQ(summary["status"], "finished");
  ASSERT_TRUE(summary.contains("arch")) << summary["log"].dump(1);
  const json& arch = summary["arch"];
  EXPECT_GE(arch["span"].get<double>(), 1.75) << arch.dump(1);
  EXPECT_GT(arch["height"].get<double>(), 0.0);
  EXPECT_FALSE(arch["cohesive"].get<bool>()) << "B/d = 1.75 is a free-flowing clog's";
  EXPECT_NEAR(arch["orifice_ratio"].get<double>(), 1.75 / scenario.settings.sizes.mean_diameter(), 1e-12);
  EXPECT_EQ(arch["critical_ratio"].get<double>(), 4.0);
  EXPECT_EQ(arch["count"].get<std::size_t>(), arch["particles"].size());
  EXPECT_GE(arch["count"].get<std::size_t>(), 2u);
  EXPECT_EQ(arch["remaining"], summary["particles"]["remaining"]);
  EXPECT_GT(arch["remaining"].get<int>(), 0);
  EXPECT_GE(arch["found"].get<double>() - arch["flow_stopped"].get<double>(), scenario.settings.clogging.quiet_time);
  // The run ended there, well before time.stop, with a note in its log; its report says so.
  EXPECT_LT(summary["phases"]["end"].get<double>(), scenario.settings.stop - 1.0);
  EXPECT_NEAR(summary["phases"]["end"].get<double>(), arch["found"].get<double>(), 2 * scenario.settings.step);
  EXPECT_NE(summary["log"].back().get<std::string>().find("over an arch of"), std::string::npos) << summary["log"].dump(1);
  const std::string report = format_report(returned);
  EXPECT_NE(report.find("arch             arch (clog) at t = "), std::string::npos) << report;
}

TEST_F(ArchRun, AHopperThatDrainsHasNoArchBlock) {
  const io::Scenario scenario = clogging_example(5.0, {"time.stop=60"});  // drained by t = 45
  run_scenario(scenario, options_in(dir_));
  const json summary = summary_in(dir_);
  EXPECT_EQ(summary["status"], "finished");
  EXPECT_FALSE(summary.contains("arch")) << summary["arch"].dump(1);
  EXPECT_GT(summary["particles"]["discharged"].get<int>(), 100);
  // What is left rests in the flat bottom's dead zones beside the opening: at rest, nothing
  // out, but no arch over it.
  EXPECT_GT(summary["particles"]["remaining"].get<int>(), 0);
  for (const auto& line : summary["log"]) EXPECT_EQ(line.get<std::string>().find("arch"), std::string::npos) << line;
  EXPECT_EQ(format_report(summary).find("arch "), std::string::npos);
}

using hopperdem::test_support::after_steps;

TEST_F(ArchRun, ACheckpointBeforeTheArchResumesToTheSameSummary) {
  const io::Scenario scenario = clogging_example(1.75);
  run_scenario(scenario, options_in(dir_ / "whole"));
  const json whole = summary_in(dir_ / "whole");
  ASSERT_TRUE(whole.contains("arch"));
  // Interrupted after the flow has stopped, before the quiet time has passed: the arch is yet
  // to be found, from the saved outlet's bookkeeping.
  const double stopped = whole["arch"]["flow_stopped"].get<double>();
  RunOptions options = options_in(dir_ / "resumed");
  options.interrupted = after_steps(static_cast<std::uint64_t>(std::llround((stopped + 0.5) / scenario.settings.step)));
  EXPECT_EQ(run_scenario(scenario, options)["status"], "interrupted");
  EXPECT_FALSE(summary_in(dir_ / "resumed").contains("arch"));
  options.interrupted = nullptr;
  EXPECT_EQ(resume_run(options)["status"], "finished");
  test_support::expect_same_run_outputs(dir_ / "whole", dir_ / "resumed", true);
}

TEST_F(ArchRun, ACheckpointAfterTheArchOfARunThatGoesOnKeepsIt) {
  // discharge.stop_on_arch = false: the arch is found and the run goes on to its stop; a
  // checkpoint in between carries the arch (in a measurement block), which is not found again.
  const io::Scenario scenario = clogging_example(1.75, {"discharge.stop_on_arch=false", "time.stop=30"});
  run_scenario(scenario, options_in(dir_ / "whole"));
  const json whole = summary_in(dir_ / "whole");
  ASSERT_TRUE(whole.contains("arch"));
  EXPECT_FALSE(whole["arch"]["stopped_run"].get<bool>());
  EXPECT_NEAR(whole["phases"]["end"].get<double>(), 30.0, 2 * scenario.settings.step);
  const double found = whole["arch"]["found"].get<double>();
  ASSERT_LT(found, 29.0);
  RunOptions options = options_in(dir_ / "resumed");
  options.interrupted = after_steps(static_cast<std::uint64_t>(std::llround((found + 0.5) / scenario.settings.step)));
  EXPECT_EQ(run_scenario(scenario, options)["status"], "interrupted");
  EXPECT_EQ(summary_in(dir_ / "resumed")["arch"], whole["arch"]);
  options.interrupted = nullptr;
  EXPECT_EQ(resume_run(options)["status"], "finished");
  test_support::expect_same_run_outputs(dir_ / "whole", dir_ / "resumed", true);
}

TEST(Arch, CohesiveIsAboveTheFreeFlowingCriticalRatio) {
  Settings s;
  s.dimension = 3;
  s.sizes.polydispersity = 0.0;
  ArchEvent arch;
  arch.shape.particles = {4, 7};
  for (const auto& [orifice, cohesive] : {std::pair{4.5, false}, std::pair{6.0, true}}) {
    s.hopper.orifice = orifice;
    const auto block = arch_summary(arch, s);
    EXPECT_EQ(block["critical_ratio"].get<double>(), 4.94);
    EXPECT_EQ(block["cohesive"].get<bool>(), cohesive) << orifice;
    EXPECT_TRUE(block.contains("span_largest"));
  }
  s.dimension = 2;
  s.hopper.orifice = 4.5;
  EXPECT_TRUE(arch_summary(arch, s)["cohesive"].get<bool>());  // discs: R_c = 4
}

}  // namespace
}  // namespace hopperdem
