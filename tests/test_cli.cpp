// The command line: each class of bad input gets a clear message naming file, key, value and
// what is allowed, a non-zero exit, and no summary.json; a good run writes every output.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <signal.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>
#include <vector>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <memory>
#include <sstream>
#include <string>

#include "test_files.hpp"

namespace {

namespace fs = std::filesystem;

struct Result {
  int exit_code;
  std::string output;
};

// Runs a shell command line, its stderr with its stdout.
Result run_shell(const std::string& command) {
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen((command + " 2>&1").c_str(), "r"), pclose);
  std::string output;
  std::array<char, 4096> buffer;
  while (fgets(buffer.data(), buffer.size(), pipe.get())) output += buffer.data();
  const int status = pclose(pipe.release());
  return {WEXITSTATUS(status), output};
}

// Runs hopperdem with `arguments`.
Result run(const std::string& arguments) { return run_shell(std::string(HOPPERDEM_BINARY) + " " + arguments); }

// Starts hopperdem with `arguments`, its output into `log`; returns the process id.
pid_t start(const std::vector<std::string>& arguments, const fs::path& log) {
  std::vector<std::string> words{HOPPERDEM_BINARY};
  words.insert(words.end(), arguments.begin(), arguments.end());
  std::vector<char*> argv;
  for (auto& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t files;
  posix_spawn_file_actions_init(&files);
  posix_spawn_file_actions_addopen(&files, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&files, 1, 2);
  pid_t pid = 0;
  EXPECT_EQ(posix_spawn(&pid, argv[0], &files, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&files);
  return pid;
}

int exit_code_of(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

// Waits until the run writing into `out` has reached its third snapshot (t = 6 of 40).
void wait_for_progress(const fs::path& out) {
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (!fs::exists(out / "snapshots" / "snapshot_00003.vtp") && std::chrono::steady_clock::now() < give_up)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
}

using hopperdem::test_support::read_file;

class CommandLine : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = hopperdem::test_support::own_test_directory();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }

  // A run of a few seconds on one thread, long enough to be interrupted.
  fs::path long_scenario() {
    const fs::path path = dir_ / "long.toml";
    std::ofstream(path) << "[simulation]\ndimension = 2\nthreads = 1\nseed = 2\n[particles]\ncount = 400\n"
                           "[hopper]\ndiameter = 16\norifice = 6\nheight = 30\n"
                           "[time]\nopen = 20\nstop = 40\n[fill]\nrate = 40\ninitial_speed = 2\n"
                           "[output]\nsnapshot_interval = 2\n";
    return path;
  }

  // The outputs a resumed run must reproduce byte for byte.
  void expect_same_outputs(const fs::path& expected, const fs::path& actual) {
    for (const char* name : {"timeseries.csv", "discharge.csv", "slices.csv", "snapshots.csv", "wall_stress.csv",
                             "fields_static.vti", "fields_dynamic.vti"})
      EXPECT_TRUE(read_file(expected / name) == read_file(actual / name)) << name << " differs";
    EXPECT_TRUE(read_file(expected / "snapshots" / "snapshot_00020.vtp") ==
                read_file(actual / "snapshots" / "snapshot_00020.vtp"));
  }
  void TearDown() override { fs::remove_all(dir_); }

  // A small, quick 2D hopper; `extra` is appended (TOML).
  fs::path scenario(const std::string& extra, const std::string& name = "scenario.toml") {
    const fs::path path = dir_ / name;
    std::ofstream(path) << "[simulation]\ndimension = 2\n[particles]\ncount = 60\n"
                           "[hopper]\ndiameter = 10\norifice = 6\nheight = 20\n"
                           "[time]\nopen = 4\nstop = 9\n[fill]\nrate = 40\n[output]\nsnapshot_interval = 2\n"
                        << extra;
    return path;
  }

  // Runs with a bad scenario and checks the exit code, the message and that nothing that looks
  // like a finished result was written.
  void expect_rejected(const std::string& extra, const std::vector<std::string>& fragments, int exit_code = 1) {
    const fs::path file = scenario(extra);
    const fs::path out = dir_ / "out";
    const Result r = run("run " + file.string() + " --out " + out.string());
    EXPECT_EQ(r.exit_code, exit_code) << r.output;
    for (const auto& fragment : fragments) EXPECT_NE(r.output.find(fragment), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out / "summary.json"));
  }

  fs::path dir_;
};

TEST_F(CommandLine, UnknownKeySuggestsTheClosestName) {
  expect_rejected("[contact]\nwall_fricton = 0.3\n",
                  {"scenario.toml", "unknown setting 'contact.wall_fricton'", "did you mean 'contact.wall_friction'"});
}
TEST_F(CommandLine, UnknownTableIsRejected) {
  expect_rejected("[hoper]\ndiameter = 3\n", {"unknown table [hoper]", "did you mean [hopper]"});
}
TEST_F(CommandLine, WrongType) {
  expect_rejected("[contact]\nlaw = 3\n", {"'contact.law' = 3", "expected a string", "hertz, ci, hooke"});
}
TEST_F(CommandLine, UnknownChoice) {
  expect_rejected("[contact]\nlaw = \"newton\"\n", {"'contact.law' = 'newton'", "hertz, ci, hooke"});
}
TEST_F(CommandLine, NonPositiveCount) {
  const Result r = run("check " + scenario("").string() + " --set particles.count=0");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("'particles.count' = 0"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("an integer in [1"), std::string::npos) << r.output;
}
// A bad --set value names the --set argument, not the scenario file (whose line 1 it is not).
TEST_F(CommandLine, BadSetValueNamesTheArgument) {
  for (const char* value : {"-3", "abc"}) {
    const Result r = run("check " + scenario("").string() + " --set hopper.orifice=" + value);
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_NE(r.output.find("--set 'hopper.orifice=" + std::string(value) + "': setting 'hopper.orifice'"),
              std::string::npos)
        << r.output;
    EXPECT_EQ(r.output.find("scenario.toml"), std::string::npos) << r.output;
  }
  // The file's own bad value still names its line.
  const Result r = run("check " + scenario("[contact]\nfriction = -1\n").string());
  EXPECT_NE(r.output.find("scenario.toml:"), std::string::npos) << r.output;
}
TEST_F(CommandLine, OrificeNotSmallerThanDiameter) {
  const fs::path file = scenario("");
  const Result r = run("check " + file.string() + " --set hopper.orifice=12");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("hopper.orifice = 12 must be smaller than hopper.diameter = 10"), std::string::npos)
      << r.output;
}
TEST_F(CommandLine, HalfAngleOutOfRange) {
  for (const char* angle : {"0", "95", "-10"}) {
    const Result r = run("check " + scenario("").string() + " --set hopper.half_angle=" + angle);
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_NE(r.output.find("'hopper.half_angle' = " + std::string(angle)), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("in (0, 90]"), std::string::npos) << r.output;
  }
}
TEST_F(CommandLine, NegativeFriction) {
  expect_rejected("[contact]\nfriction = -0.2\n", {"'contact.friction' = -0.2", ">= 0"});
}
TEST_F(CommandLine, PolydispersityOutsideUnitInterval) {
  const Result r = run("check " + scenario("").string() + " --set particles.polydispersity=1");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("'particles.polydispersity' = 1"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("in [0, 1)"), std::string::npos) << r.output;
}
// Mixtures: the sizes and fractions must pair up, lie in (0, 1] (σ is the largest diameter),
// be distinct and belong to a discrete distribution; a good mixture checks, and its smallest
// size sets the time-step limit.
TEST_F(CommandLine, MixturesAreCheckedAndTheSmallestSizeSetsTheStep) {
  auto check = [&](const std::string& sets) { return run("check " + scenario("").string() + " " + sets); };
  const std::string discrete = "--set particles.distribution=discrete ";
  auto expect_refused = [&](const std::string& sets, const std::string& fragment) {
    const Result r = check(sets);
    EXPECT_EQ(r.exit_code, 1) << sets;
    EXPECT_NE(r.output.find(fragment), std::string::npos) << r.output;
  };
  expect_refused(discrete + "--set particles.sizes=[1,0.5] --set particles.fractions=[1]",
                 "needs particles.sizes and particles.fractions of the same length");
  expect_refused(discrete + "--set particles.sizes=[2,1] --set particles.fractions=[1,1]",
                 "particles.sizes[0] = 2 must be in (0, 1]: sigma is the largest diameter");
  expect_refused(discrete + "--set particles.sizes=[1,1] --set particles.fractions=[1,1]", "lists 1 twice");
  expect_refused(discrete + "--set particles.sizes=[1,0.5] --set particles.fractions=[0,0]", "must not all be 0");
  expect_refused("--set particles.sizes=[1,0.5]", "are for particles.distribution = \"discrete\"");
  expect_refused("--set particles.distribution=lognormal --set particles.median=0.4 --set particles.size_min=0.5",
                 "must be below 1 and at most particles.median");
  const Result mono = check("--set time.step=0.0005"),
               mixture = check(discrete + "--set particles.sizes=[1,0.5] --set particles.fractions=[1,1] --set time.step=0.0005");
  ASSERT_EQ(mixture.exit_code, 0) << mixture.output;
  auto limit = [](const std::string& output) {
    const auto at = output.find("time-step limit ");
    return std::stod(output.substr(at + 16));
  };
  EXPECT_LT(limit(mixture.output), 0.7 * limit(mono.output));  // half the diameter: an eighth of the mass
}

TEST_F(CommandLine, TimeStepTooLargeNamesTheLimit) {
  const Result r = run("check " + scenario("").string() + " --set time.step=0.01");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("time.step = 0.01 is too large"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("allowed: time.step <="), std::string::npos) << r.output;
}
// Refused before it starts, by check and by run: a scenario that cannot fit in memory, with
// the estimate and the machine's memory; a neighbour grid too large to index.
TEST_F(CommandLine, ScenarioTooLargeForMemoryIsRefusedWithTheEstimate) {
  const std::string too_many = " --set simulation.dimension=3 --set particles.count=200000000";
  const Result r = run("check " + scenario("").string() + too_many);
  EXPECT_EQ(r.exit_code, 1);
  for (const char* fragment : {"this run needs about", "GiB", "pair list", "more than this machine's",
                               "particles.count = 200000000"})
    EXPECT_NE(r.output.find(fragment), std::string::npos) << fragment << "\n" << r.output;
  const fs::path out = dir_ / "out";
  const Result started = run("run " + scenario("").string() + too_many + " --out " + out.string());
  EXPECT_EQ(started.exit_code, 1);
  EXPECT_NE(started.output.find("this run needs about"), std::string::npos) << started.output;
  EXPECT_FALSE(fs::exists(out / "summary.json"));
}
TEST_F(CommandLine, CheckPrintsTheMemoryEstimate) {
  const Result r = run("check " + scenario("").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("# memory: about"), std::string::npos) << r.output;
}
// How long a run takes, said before it starts; a run past a day is warned of, with the
// settings that make it so (time.step = 1e-300 once passed without a word about its 10^305 steps).
TEST_F(CommandLine, CheckPrintsHowLongTheRunTakes) {
  const Result r = run("check " + scenario("").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("# run: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("particle-steps"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("warning"), std::string::npos) << r.output;
}
TEST_F(CommandLine, ARunPastADayIsWarnedOf) {
  const Result r = run("check " + scenario("").string() + " --set time.step=1e-300");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  for (const char* fragment : {"# warning: ", "years", "time.step = 1e-300", "is that what you meant?"})
    EXPECT_NE(r.output.find(fragment), std::string::npos) << fragment << "\n" << r.output;
}
TEST_F(CommandLine, CheckRefusesAGridTooLargeToIndex) {
  const Result r = run("check " + scenario("").string() + " --set hopper.diameter=1e5 --set hopper.height=1e5");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("neighbour cells"), std::string::npos) << r.output;
}

TEST_F(CommandLine, InvalidTomlNamesTheLine) {
  const fs::path file = dir_ / "broken.toml";
  std::ofstream(file) << "[hopper]\ndiameter = = 3\n";
  const Result r = run("check " + file.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("broken.toml:2"), std::string::npos) << r.output;
}
TEST_F(CommandLine, UnreadableScenario) {
  const Result r = run("run " + (dir_ / "missing.toml").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("cannot read scenario file"), std::string::npos) << r.output;
}
TEST_F(CommandLine, UnreadableParticleFile) {
  const fs::path file = scenario("");
  const Result r = run("run " + file.string() + " --set fill.method=file --set particles.file=nothere.csv --out " +
                       (dir_ / "out").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("nothere.csv"), std::string::npos) << r.output;
}
TEST_F(CommandLine, UnwritableOutputFolder) {
  const fs::path blocker = dir_ / "a_file";
  std::ofstream(blocker) << "x";
  const Result r = run("run " + scenario("").string() + " --out " + (blocker / "out").string());
  EXPECT_EQ(r.exit_code, 4);
  EXPECT_NE(r.output.find((blocker / "out").string()), std::string::npos) << r.output;
}
TEST_F(CommandLine, CheckPrintsResolvedSettings) {
  const Result r = run("check " + scenario("").string() + " --set contact.law=hertz");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("law = 'hertz'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("stability_factor = 0.3\n"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("modulus = 50000"), std::string::npos) << r.output;  // a default, resolved
  EXPECT_NE(r.output.find("time-step limit"), std::string::npos) << r.output;
}

TEST_F(CommandLine, ResolvedSettingsAreAValidScenarioThatResolvesTheSame) {
  const Result first = run("check " + scenario("").string() + " --set contact.law=hooke");
  ASSERT_EQ(first.exit_code, 0) << first.output;
  const fs::path resolved = dir_ / "resolved.toml";
  std::ofstream(resolved) << first.output.substr(0, first.output.find("\n# derived"));
  const Result second = run("check " + resolved.string());
  ASSERT_EQ(second.exit_code, 0) << second.output;
  auto body = [](const std::string& s) { return s.substr(s.find('\n')); };  // drop the file-name line
  EXPECT_EQ(body(first.output), body(second.output));
}

TEST_F(CommandLine, RunWritesEveryOutput) {
  const fs::path out = dir_ / "out";
  const Result r = run("run " + scenario("").string() + " --out " + out.string() + " --set simulation.seed=7");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* name : {"run.json", "timeseries.csv", "discharge.csv", "summary.json", "particles.pvd",
                           "fields_static.vti", "fields_dynamic.vti"})
    EXPECT_TRUE(fs::exists(out / name)) << name;
  const auto summary = nlohmann::json::parse(std::ifstream(out / "summary.json"));
  EXPECT_EQ(summary["status"], "finished");
  EXPECT_EQ(summary["fields"]["grid"], "plane");
  EXPECT_GT(summary["fields"]["samples"]["dynamic"].get<int>(), 0);
  EXPECT_TRUE(summary["flow_pattern"]["verdict"].is_string()) << summary.dump(2);
  EXPECT_NE(r.output.find("flow pattern     " + summary["flow_pattern"]["verdict"].get<std::string>()), std::string::npos)
      << r.output;  // the verdict on the report too (issue 41)
  EXPECT_EQ(summary["particles"]["inserted"], 60);
  EXPECT_EQ(summary["particles"]["inserted"].get<int>(),
            summary["particles"]["discharged"].get<int>() + summary["particles"]["remaining"].get<int>());
  EXPECT_TRUE(summary["discharge"]["mean_rate"].is_number()) << summary.dump(2);
  EXPECT_GT(summary["performance"]["particle_steps_per_second"].get<double>(), 0.0);
  const auto record = nlohmann::json::parse(std::ifstream(out / "run.json"));
  EXPECT_EQ(record["seed"], 7);
  EXPECT_EQ(record["settings"]["simulation"]["seed"], 7);
  EXPECT_TRUE(fs::exists(out / "snapshots" / "snapshot_00001.vtp"));
  // Each particle's coordination and contact normal force in the snapshots, for ParaView.
  const std::string vtp = read_file(out / "snapshots" / "snapshot_00001.vtp");
  EXPECT_NE(vtp.find("Name=\"coordination\""), std::string::npos);
  EXPECT_NE(vtp.find("Name=\"contact_normal_force\""), std::string::npos);
  // run.log: the run's notes and its report, as a sweep's child logs are (issue 41).
  const std::string log = read_file(out / "run.log");
  EXPECT_NE(log.find("filling complete"), std::string::npos) << log;
  EXPECT_NE(log.find("discharge rate   "), std::string::npos) << log;
  // timeseries.csv ends with one row at t_stop, not two (issue 41).
  std::vector<std::string> rows;
  std::ifstream series(out / "timeseries.csv");
  for (std::string line; std::getline(series, line);) rows.push_back(line);
  ASSERT_GE(rows.size(), 3u);
  EXPECT_NE(rows[rows.size() - 1], rows[rows.size() - 2]);
}

// snapshots.csv's "fill" snapshot is taken while filling: 20 discs at 40 a time unit are in by
// t = 0.5, and t_open / 2 = 2 found the bed settling (issue 41).
TEST_F(CommandLine, TheFillSnapshotIsTakenWhileFilling) {
  const fs::path out = dir_ / "out";
  const Result r = run("run " + scenario("").string() + " --out " + out.string() +
                       " --no-plot --set particles.count=20 --set time.stop=5");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream index(out / "snapshots.csv");
  std::string labelled;
  for (std::string line; std::getline(index, line);)
    if (line.find(",fill,snapshots/") != std::string::npos) labelled = line;
  EXPECT_NE(labelled.find(",fill,fill,"), std::string::npos) << "the fill snapshot, in another phase: " << labelled;
}

// The SI preset (a steel cone and 4 mm pellets, issue 41), cut small: check prints its settings
// in SI, and the run's summary.json and report give the rate in kg/s, its phases in s.
TEST_F(CommandLine, TheSiPresetReportsItsRateInKilogramsPerSecond) {
  const std::string preset = std::string(HOPPERDEM_EXAMPLES) + "/si/pellet-silo.toml";
  const std::string small = " --set particles.count=400 --set time.open=0.3 --set time.stop=0.8";
  const Result checked = run("check " + preset + small);
  ASSERT_EQ(checked.exit_code, 0) << checked.output;
  EXPECT_NE(checked.output.find("#   hopper.orifice = 0.024 m"), std::string::npos) << checked.output;
  EXPECT_NE(checked.output.find("orifice = 6\n"), std::string::npos) << checked.output;  // 24 mm over sigma = 4 mm
  const fs::path out = dir_ / "si";
  const Result r = run("run " + preset + small + " --no-plot --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto summary = nlohmann::json::parse(std::ifstream(out / "summary.json"));
  const auto& si = summary["si"];
  ASSERT_TRUE(si["discharge_rate_kg_per_s"].is_number()) << summary.dump(2);
  const double m = 900 * std::numbers::pi / 6 * 0.004 * 0.004 * 0.004, tau = std::sqrt(0.004 / 9.81);
  EXPECT_NEAR(si["discharge_rate_kg_per_s"].get<double>(), summary["discharge"]["mean_rate"].get<double>() * m / tau, 1e-12);
  EXPECT_NEAR(si["phases_s"]["open"].get<double>(), 0.3, 1e-12);
  EXPECT_NE(r.output.find(" kg/s) over t = "), std::string::npos) << r.output;
}

// A run stopped soon after the gate opened: the bed mostly inside is a warning in summary.json
// and on the report, as is a coefficient of a model the run does not use (issue 41).
TEST_F(CommandLine, RunCutShortWarnsOnTheReport) {
  const fs::path out = dir_ / "out";
  const Result r = run("run " + scenario("").string() + " --out " + out.string() +
                       " --no-plot --set time.stop=4.3 --set contact.rolling_friction=0.3");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto summary = nlohmann::json::parse(std::ifstream(out / "summary.json"));
  bool inside = false, unused = false;
  for (const auto& w : summary["warnings"]) {
    inside = inside || w.get<std::string>().find("still inside") != std::string::npos;
    unused = unused || w.get<std::string>().find("contact.rolling_friction = 0.3 is read only with") != std::string::npos;
  }
  EXPECT_TRUE(inside) << summary["warnings"].dump();
  EXPECT_TRUE(unused) << summary["warnings"].dump();  // the scenario's own, kept with the run's
  const Result checked = run("check " + scenario("").string() + " --set contact.rolling_friction=0.3");
  EXPECT_NE(checked.output.find("# warning: "), std::string::npos) << checked.output;
  EXPECT_NE(r.output.find("warning          the run ended at time.stop = 4.3 with"), std::string::npos) << r.output;
}

// A sweep over three orifices: one run each, sweep.csv with a row per run, Beverloo fitted
// over them in sweep.json, the picture; a second call with --reuse keeps them all.
TEST_F(CommandLine, SweepRunsTheGridAndFitsBeverloo) {
  const fs::path out = dir_ / "sweep";
  const std::string command = "sweep " + scenario("").string() + " --vary hopper.orifice=4:6:1 --no-plot --jobs 2 --out " +
                              out.string();
  const Result r = run(command);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string csv = read_file(out / "sweep.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 4) << csv;
  EXPECT_NE(csv.find("orifice-4,finished,4,"), std::string::npos) << csv;
  EXPECT_NE(csv.find("orifice-6,finished,6,"), std::string::npos) << csv;
  // No run arched (false, no span or height); no cohesion block yet: no Bond number.
  EXPECT_NE(csv.find(",flow_pattern,arched,arch_span,arch_height,bond_number\n"), std::string::npos) << csv;
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n') - 1, [&] {
    std::ptrdiff_t n = 0;
    for (std::size_t at = csv.find(",false,,,\n"); at != std::string::npos; at = csv.find(",false,,,\n", at + 1)) ++n;
    return n;
  }()) << csv;
  const auto report = nlohmann::json::parse(std::ifstream(out / "sweep.json"));
  EXPECT_TRUE(report["critical_outlets"]["points"].empty()) << "only the orifice varied";
  ASSERT_EQ(report["beverloo_fits"].size(), 1u) << report.dump(2);
  EXPECT_TRUE(report["beverloo_fits"][0]["r2"].is_number());
  EXPECT_TRUE(fs::exists(out / "sweep_orifice.png")) << read_file(out / "plot.log");
  const Result again = run(command + " --reuse");
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NE(again.output.find("(kept from an earlier run)"), std::string::npos) << again.output;
}

// A heap poured in a box: the run's report gives its angle of repose, and a sweep over the
// friction puts each run's angle, spread and verdict in sweep.csv and draws it.
TEST_F(CommandLine, HeapSweepGivesTheAngleOfRepose) {
  const fs::path file = dir_ / "heap.toml";
  std::ofstream(file) << "[simulation]\ndimension = 2\nthreads = 1\n[particles]\ncount = 150\npolydispersity = 0.2\n"
                         "[container]\nkind = \"box\"\n[box]\nwidth = 60\nheight = 20\n[contact]\nlaw = \"hertz\"\n"
                         "[time]\nopen = 16\nstop = 17\n[fill]\nfeed_width = 6\nrate = 12\nthickness = 6\n"
                         "[fields]\nenabled = false\n";
  const Result single = run("run " + file.string() + " --no-plot --out " + (dir_ / "heap").string());
  ASSERT_EQ(single.exit_code, 0) << single.output;
  EXPECT_NE(single.output.find("angle of repose  "), std::string::npos) << single.output;
  EXPECT_EQ(single.output.find("discharge rate"), std::string::npos) << single.output;  // a box discharges nothing

  const fs::path out = dir_ / "sweep";
  const Result r = run("sweep " + file.string() + " --vary contact.friction=0.3,0.6 --no-plot --jobs 2 --out " +
                       out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string csv = read_file(out / "sweep.csv");
  const std::string header = csv.substr(0, csv.find('\n'));
  ASSERT_NE(header.find(",repose_angle,repose_spread,repose_left,repose_right,repose_free_standing"),
            std::string::npos)
      << header;
  auto cells = [](const std::string& line) {
    std::vector<std::string> out;
    std::stringstream parts(line);
    for (std::string cell; std::getline(parts, cell, ',');) out.push_back(cell);
    return out;
  };
  const std::vector<std::string> columns = cells(header);
  const auto angle_column = std::find(columns.begin(), columns.end(), "repose_angle") - columns.begin();
  for (const char* friction : {"0.3", "0.6"}) {
    const std::string name = std::string("friction-") + friction;
    const auto summary = nlohmann::json::parse(std::ifstream(out / "runs" / name / "summary.json"));
    ASSERT_TRUE(summary["repose"]["angle_mean"].is_number()) << summary["repose"].dump(2);
    const double angle = summary["repose"]["angle_mean"].get<double>();  // of a heap a few grains high: the plumbing only
    EXPECT_LT(std::abs(angle), 45.0);
    const auto row = csv.find("\n" + name + ",finished,");
    ASSERT_NE(row, std::string::npos) << csv;
    const std::vector<std::string> values = cells(csv.substr(row + 1, csv.find('\n', row + 1) - row - 1));
    ASSERT_EQ(values.size(), columns.size()) << csv;
    EXPECT_NEAR(std::stod(values[angle_column]), angle, 1e-9);
    EXPECT_EQ(values.back(), summary["repose"]["free_standing"].get<bool>() ? "true" : "false");
  }
  EXPECT_TRUE(fs::exists(out / "sweep_friction.png")) << read_file(out / "plot.log");
}

// A sweep over the orifice and a second key (issue 28): at B = 1.5 the flow arches (the run
// ends with an arch: arched, its span and height in sweep.csv), at B = 6 it flows; sweep.json
// brackets the critical outlet between them for each value of the other key, and the picture
// of the critical outlet is drawn.
TEST_F(CommandLine, SweepOverOrificeAndCohesionBracketsTheCriticalOutlet) {
  const fs::path out = dir_ / "sweep";
  const Result r = run("sweep " + scenario("[fields]\nenabled = false\n").string() +
                       " --vary hopper.orifice=1.5,6 --vary contact.friction=0.3,0.6 --jobs 2 --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string csv = read_file(out / "sweep.csv");
  for (const char* friction : {"0.3", "0.6"}) {
    const std::string arched = std::string("orifice-1.5_friction-") + friction + ",finished,1.5,";
    const auto row = csv.find(arched);
    ASSERT_NE(row, std::string::npos) << csv;
    const std::string line = csv.substr(row, csv.find('\n', row) - row);
    EXPECT_NE(line.find(",true,"), std::string::npos) << line;
    const auto summary = nlohmann::json::parse(std::ifstream(out / "runs" / (std::string("orifice-1.5_friction-") + friction) / "summary.json"));
    ASSERT_TRUE(summary.contains("arch")) << summary["log"].dump(1);
    std::vector<std::string> cells;
    std::stringstream parts(line + ",");
    for (std::string cell; std::getline(parts, cell, ',');) cells.push_back(cell);
    const auto at = std::find(cells.begin(), cells.end(), "true") - cells.begin();
    ASSERT_LT(at + 2, static_cast<std::ptrdiff_t>(cells.size())) << line;
    EXPECT_DOUBLE_EQ(std::stod(cells[at + 1]), summary["arch"]["span"].get<double>()) << line;
    EXPECT_DOUBLE_EQ(std::stod(cells[at + 2]), summary["arch"]["height"].get<double>()) << line;
    EXPECT_NE(csv.find(std::string("orifice-6_friction-") + friction + ",finished,6,"), std::string::npos) << csv;
  }
  const auto report = nlohmann::json::parse(std::ifstream(out / "sweep.json"));
  const auto& critical = report["critical_outlets"];
  ASSERT_EQ(critical["points"].size(), 2u) << critical.dump(2);
  for (const auto& point : critical["points"]) {
    EXPECT_EQ(point["largest_arched"], 1.5) << point.dump();
    EXPECT_EQ(point["smallest_flowed"], 6.0) << point.dump();
    EXPECT_EQ(point["critical_outlet"], 3.75) << point.dump();
    EXPECT_TRUE(point["bond_number"].is_null());
  }
  EXPECT_EQ(critical["x"], "contact.friction");
  ASSERT_EQ(critical["fits"].size(), 1u) << critical.dump(2);
  EXPECT_NEAR(critical["fits"][0]["intercept"].get<double>(), 3.75, 1e-12);
  EXPECT_NEAR(critical["fits"][0]["slope"].get<double>(), 0.0, 1e-12);
  EXPECT_TRUE(fs::exists(out / "sweep_critical_outlet.png")) << read_file(out / "plot.log");
}

TEST_F(CommandLine, SweepRefusesABadVariationBeforeAnyRun) {
  const fs::path out = dir_ / "sweep";
  auto expect_refused = [&](const std::string& vary, const std::string& fragment) {
    const Result r = run("sweep " + scenario("").string() + " --vary " + vary + " --out " + out.string());
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find(fragment), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out / "runs"));
  };
  expect_refused("hopper.orifice=6:4:1", "--vary hopper.orifice=6:4:1: a range needs step > 0 and stop >= start");
  expect_refused("hopper.orifice=4:x:1", "'x' is not a number");
  expect_refused("hopper.orifice", "expected KEY=start:stop:step or KEY=a,b,c");
  expect_refused("hopper.orfice=4,5", "hopper.orfice");
  expect_refused("hopper.orifice=4,12", "orifice");  // B = 12 is not smaller than D = 10
}

// A clogging study at two small orifices, a few clogs each: one run per orifice, each with its
// clogs.csv, then clogging.csv, the fits in clogging.json and the picture.
TEST_F(CommandLine, CloggingStudyRunsEachOrificeToItsClogs) {
  const fs::path out = dir_ / "clogging";
  const fs::path file = dir_ / "clogging.toml";
  std::ofstream(file) << "[simulation]\ndimension = 2\nthreads = 1\n[particles]\ncount = 120\n"
                         "[hopper]\ndiameter = 10\norifice = 3\nheight = 30\n[time]\nopen = 12\nstop = 600\n"
                         "[fill]\nrate = 30\ninitial_speed = 2\nfeed = true\n[fields]\nenabled = false\n"
                         "[output]\nsnapshot_interval = 0\n";
  const Result r = run("study clogging " + file.string() + " --orifice 2,2.25 --clogs 4 --jobs 2 --no-plot --out " +
                       out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string csv = read_file(out / "clogging.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 3) << csv;
  for (const char* run_name : {"orifice-2", "orifice-2.25"}) {
    const std::string clogs = read_file(out / "runs" / run_name / "clogs.csv");
    EXPECT_EQ(std::count(clogs.begin(), clogs.end(), '\n'), 5) << run_name << "\n" << clogs;
  }
  const auto report = nlohmann::json::parse(std::ifstream(out / "clogging.json"));
  EXPECT_EQ(report["runs"].size(), 2u);
  EXPECT_EQ(report["runs"][0]["status"], "finished");
  EXPECT_EQ(report["runs"][0]["avalanches"]["count"], 3);  // the first, from t_open, left out
  EXPECT_TRUE(report["fits"]["exponential_growth"]["rate"].is_number()) << report.dump(2);
  EXPECT_TRUE(fs::exists(out / "clogging.png")) << read_file(out / "plot.log");
}

TEST_F(CommandLine, CloggingStudyRefusesBadArgumentsBeforeAnyRun) {
  const fs::path out = dir_ / "clogging";
  auto expect_refused = [&](const std::string& arguments, const std::string& fragment) {
    const Result r = run("study clogging " + scenario("").string() + " " + arguments + " --out " + out.string());
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find(fragment), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out / "runs"));
  };
  expect_refused("--orifice 2,x", "--orifice 2,x: 'x' is not a positive number");
  expect_refused("--orifice 3", "give two orifices or more");
  expect_refused("--orifice 3,3", "3 is given twice");
  expect_refused("--orifice 3,12", "hopper.orifice = 12 must be smaller than hopper.diameter = 10");
  expect_refused("--orifice 3,4 --set container.kind=box", "clogging.enabled = true needs container.kind = \"hopper\"");
}

// SIGTERM (and SIGINT) ends the step, checkpoints, writes the outputs so far, marks the run
// interrupted and exits 128 + the signal; `resume` then finishes the same run.
TEST_F(CommandLine, SignalCheckpointsAndResumeFinishesTheSameRun) {
  const fs::path file = long_scenario(), full = dir_ / "full", cut = dir_ / "cut";
  ASSERT_EQ(run("run " + file.string() + " --out " + full.string() + " --no-plot").exit_code, 0);
  for (int signal_number : {SIGTERM, SIGINT}) {
    SCOPED_TRACE(signal_number);
    fs::remove_all(cut);
    const pid_t pid = start({"run", file.string(), "--out", cut.string(), "--no-plot"}, dir_ / "log.txt");
    wait_for_progress(cut);
    kill(pid, signal_number);
    ASSERT_EQ(exit_code_of(pid), 128 + signal_number) << read_file(dir_ / "log.txt");
    EXPECT_NE(read_file(dir_ / "log.txt").find("hopperdem resume " + cut.string()), std::string::npos);
    const auto summary = nlohmann::json::parse(std::ifstream(cut / "summary.json"));
    EXPECT_EQ(summary["status"], "interrupted");
    EXPECT_LT(summary["checkpoint"]["time"].get<double>(), 40.0);
    EXPECT_TRUE(fs::exists(cut / "checkpoint.bin"));
    const Result resumed = run("resume " + cut.string() + " --no-plot");
    ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
    EXPECT_EQ(nlohmann::json::parse(std::ifstream(cut / "summary.json"))["status"], "finished");
    expect_same_outputs(full, cut);
  }
}

// A crash (SIGKILL: nothing can be written) loses only what came after the last periodic
// checkpoint; no summary.json claims the run finished.
TEST_F(CommandLine, KilledRunResumesFromItsLastPeriodicCheckpoint) {
  const fs::path file = long_scenario(), full = dir_ / "full", cut = dir_ / "cut";
  ASSERT_EQ(run("run " + file.string() + " --out " + full.string() + " --no-plot").exit_code, 0);
  const pid_t pid =
      start({"run", file.string(), "--out", cut.string(), "--no-plot", "--checkpoint-every", "1"}, dir_ / "log.txt");
  // Killed after its first periodic checkpoint and some steps more (however fast this machine).
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (!fs::exists(cut / "checkpoint.bin") && std::chrono::steady_clock::now() < give_up)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  kill(pid, SIGKILL);
  exit_code_of(pid);
  EXPECT_FALSE(fs::exists(cut / "summary.json"));
  ASSERT_TRUE(fs::exists(cut / "checkpoint.bin"));
  // Killed in a write, it may leave that write's temporary file, never a half-written output.
  std::ofstream(cut / "snapshots" / "snapshot_00009.vtp.tmp.12345") << "<VTKFile half written";
  const Result resumed = run("resume " + cut.string() + " --no-plot");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  expect_same_outputs(full, cut);
  for (const auto& entry : fs::recursive_directory_iterator(cut))  // resuming clears the temporaries
    EXPECT_EQ(entry.path().string().find(".tmp."), std::string::npos) << entry.path();
}

TEST_F(CommandLine, SecondSignalExitsAtOnce) {
  const pid_t pid = start({"run", long_scenario().string(), "--out", (dir_ / "out").string(), "--no-plot"},
                          dir_ / "log.txt");
  wait_for_progress(dir_ / "out");
  kill(pid, SIGINT);
  kill(pid, SIGINT);
  const auto before = std::chrono::steady_clock::now();
  EXPECT_EQ(exit_code_of(pid), 130);
  EXPECT_LT(std::chrono::steady_clock::now() - before, std::chrono::seconds(2));
}

TEST_F(CommandLine, ResumeErrors) {
  Result r = run("resume " + (dir_ / "nothing").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("no checkpoint.bin"), std::string::npos) << r.output;
  fs::create_directories(dir_ / "bad");
  std::ofstream(dir_ / "bad" / "checkpoint.bin") << "HDEMCKPT and then nothing of use";
  r = run("resume " + (dir_ / "bad").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("checkpoint.bin"), std::string::npos) << r.output;
  r = run("run " + scenario("").string() + " --checkpoint-every 5x");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("--checkpoint-every '5x'"), std::string::npos) << r.output;
}

// A full disk, simulated by a file-size limit (EFBIG, as ENOSPC would be): a clean error
// naming the file, and no summary.json.
TEST_F(CommandLine, FullDiskFailsCleanlyNamingTheFile) {
  const fs::path out = dir_ / "out";
  const Result r = run_shell("bash -c \"trap '' XFSZ; ulimit -f 40; exec " + std::string(HOPPERDEM_BINARY) + " run " +
                              long_scenario().string() + " --out " + out.string() + " --no-plot\"");
  EXPECT_EQ(r.exit_code, 4) << r.output;
  EXPECT_NE(r.output.find("cannot write '" + out.string()), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("File too large"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out / "summary.json"));
}

}  // namespace
