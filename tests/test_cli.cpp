// The command line: each class of bad input gets a clear message naming file, key, value and
// what is allowed, a non-zero exit, and no summary.json; a good run writes every output.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

namespace {

namespace fs = std::filesystem;

struct Result {
  int exit_code;
  std::string output;
};

Result run(const std::string& arguments) {
  const std::string command = std::string(HOPPERDEM_BINARY) + " " + arguments + " 2>&1";
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(command.c_str(), "r"), pclose);
  std::string output;
  std::array<char, 4096> buffer;
  while (fgets(buffer.data(), buffer.size(), pipe.get())) output += buffer.data();
  const int status = pclose(pipe.release());
  return {WEXITSTATUS(status), output};
}

class CommandLine : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("hopperdem_cli_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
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
TEST_F(CommandLine, TimeStepTooLargeNamesTheLimit) {
  const Result r = run("check " + scenario("").string() + " --set time.step=0.01");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("time.step = 0.01 is too large"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("allowed: time.step <="), std::string::npos) << r.output;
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
  for (const char* name : {"run.json", "timeseries.csv", "discharge.csv", "summary.json", "particles.pvd"})
    EXPECT_TRUE(fs::exists(out / name)) << name;
  const auto summary = nlohmann::json::parse(std::ifstream(out / "summary.json"));
  EXPECT_EQ(summary["status"], "finished");
  EXPECT_EQ(summary["particles"]["inserted"], 60);
  EXPECT_EQ(summary["particles"]["inserted"].get<int>(),
            summary["particles"]["discharged"].get<int>() + summary["particles"]["remaining"].get<int>());
  EXPECT_TRUE(summary["discharge"]["mean_rate"].is_number()) << summary.dump(2);
  EXPECT_GT(summary["performance"]["particle_steps_per_second"].get<double>(), 0.0);
  const auto record = nlohmann::json::parse(std::ifstream(out / "run.json"));
  EXPECT_EQ(record["seed"], 7);
  EXPECT_EQ(record["settings"]["simulation"]["seed"], 7);
  EXPECT_TRUE(fs::exists(out / "snapshots" / "snapshot_00001.vtp"));
}

}  // namespace
