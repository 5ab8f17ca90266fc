// Checkpoint and resume: a run interrupted at any step (in each phase and at each phase
// boundary, once or repeatedly) and resumed gives byte-for-byte the outputs of the run that
// never stopped; damaged, truncated or foreign checkpoints are clear errors.
#include <gtest/gtest.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>

#include "hopperdem/io/archive.hpp"
#include "hopperdem/io/checkpoint.hpp"
#include "hopperdem/errors.hpp"
#include "hopperdem/session/scenario.hpp"
#include "hopperdem/session/run.hpp"
#include "test_files.hpp"

namespace hopperdem {
namespace {

namespace fs = std::filesystem;

// Small hoppers that fill gradually, settle, discharge and stop, with snapshots, contact lists
// and both wall-stress windows on the way: every kind of state a checkpoint must carry.
// kSlidingGate: the 3D hopper as a mesh pyramid whose gate slides out over 2 time units (the
// gate's own position and motion are state too).
// kRollingSpring: the 3D hopper with the epsd rolling model (its spring's torque a history
// beside δ_t, in the pair list and the wall histories).
// kLiquidBridges: the 3D hopper with liquid bridges (a bond beside δ_t, holding beyond touch);
// kJkr: the 2D hopper with JKR adhesion on the Hertz law.
// kPeriodicSlot: a wedge of periodic depth (its images and their pairs across the seam).
// kMovingWalls: a 3D box whose floor vibrates from t = 1 and one wall tilts inwards from t = 2
// about its bottom edge (the walls are placed from their start and the time: nothing of them
// is saved).
// kChute: an inclined periodic box on a rough base of fixed particles, its profiles sampled
// from t_open (the fixed particles and the profiles' sums are state).
// kMixed: the 3D hopper in mixed precision (simulation.precision).
constexpr int kSlidingGate = 4, kRollingSpring = 5, kLiquidBridges = 6, kJkr = 7, kPeriodicSlot = 8, kMovingWalls = 9,
              kChute = 10, kMixed = 11;
std::string scenario_text(int dimension) {
  if (dimension == kMixed) {
    std::string text = scenario_text(3);
    return text.replace(text.find("seed = 5\n"), 9, "seed = 5\nprecision = \"mixed\"\n");
  }
  if (dimension == kChute)
    return "[simulation]\ndimension = 3\nseed = 5\n[particles]\ncount = 150\n"
           "[container]\nkind = \"box\"\n[box]\nwidth = 8\ndepth = 5\nheight = 14\n[periodic]\nx = true\ny = true\n"
           "[chute]\nangle = 22\nbase = \"rough\"\nprofile_interval = 0.1\n[time]\nopen = 3\nstop = 5\n"
           "[fill]\nrate = 150\ninitial_speed = 3\n"
           "[measure]\nstatic_window = [-0.5, 0]\ndynamic_window = [0.5, 1.5]\n"
           "[output]\nsnapshot_interval = 1\nsnapshot_csv = true\ncontact_csv = true\ntimeseries_interval = 0.05\n";
  if (dimension == kPeriodicSlot)
    return "[simulation]\ndimension = 3\nseed = 5\n[particles]\ncount = 150\n"
           "[container]\nkind = \"mesh\"\n[mesh]\nshape = \"wedge\"\ndepth = 5\n[periodic]\ny = true\n"
           "[hopper]\ndiameter = 8\norifice = 4\nhalf_angle = 30\nheight = 14\n[time]\nopen = 3\nstop = 5\n"
           "[fill]\nrate = 150\ninitial_speed = 3\n"
           "[measure]\nstatic_window = [-0.5, 0]\ndynamic_window = [0.5, 1.5]\n"
           "[output]\nsnapshot_interval = 1\nsnapshot_csv = true\ncontact_csv = true\ntimeseries_interval = 0.05\n";
  if (dimension == kMovingWalls)
    return "[simulation]\ndimension = 3\nseed = 5\n[particles]\ncount = 150\n"
           "[container]\nkind = \"box\"\n[box]\nwidth = 7\ndepth = 7\nheight = 14\n[time]\nopen = 3\nstop = 5\n"
           "[box.motions.floor]\nmotion = \"vibration\"\namplitude = 0.05\nfrequency = 2\nstart = 1\n"
           "[box.motions.wall_x_high]\nmotion = \"rotation\"\naxis = [0, 1, 0]\ncentre = [3.5, 0, 0]\n"
           "angular_velocity = -0.05\nramp = 0.5\nstart = 2\n"
           "[fill]\nrate = 150\ninitial_speed = 3\n"
           "[measure]\nstatic_window = [-0.5, 0]\ndynamic_window = [0.5, 1.5]\n"
           "[output]\nsnapshot_interval = 1\nsnapshot_csv = true\ncontact_csv = true\ntimeseries_interval = 0.05\n";
  if (dimension == kLiquidBridges)
    return scenario_text(3) +
           "[contact]\ncohesion = \"liquid_bridge\"\nbridge_volume = 0.002\nsurface_tension = 0.3\n"
           "wall_bridge_volume = 0.002\nwall_surface_tension = 0.2\n";
  if (dimension == kJkr)
    return scenario_text(2) + "[contact]\nlaw = \"hertz\"\ncohesion = \"jkr\"\nsurface_energy = 0.5\nwall_surface_energy = 0.3\n"
                              "[contact.hertz]\nmodulus = 5000\n";
  if (dimension == kRollingSpring)
    return scenario_text(3) +
           "[contact]\nrolling = \"epsd\"\nrolling_friction = 0.3\nwall_rolling_friction = 0.2\n";
  if (dimension == kSlidingGate)
    return "[simulation]\ndimension = 3\nseed = 5\n[particles]\ncount = 150\n"
           "[container]\nkind = \"mesh\"\n[mesh]\nshape = \"pyramid\"\ngate_speed = 2\n"
           "[hopper]\ndiameter = 7\norifice = 4\nhalf_angle = 30\nheight = 14\n[time]\nopen = 3\nstop = 5\n"
           "[fill]\nrate = 150\ninitial_speed = 3\n"
           "[measure]\nstatic_window = [-0.5, 0]\ndynamic_window = [0.5, 1.5]\n"
           "[output]\nsnapshot_interval = 1\nsnapshot_csv = true\ncontact_csv = true\ntimeseries_interval = 0.05\n";
  if (dimension == 2)
    return "[simulation]\ndimension = 2\nseed = 5\n[particles]\ncount = 80\n"
           "[hopper]\ndiameter = 10\norifice = 5\nheight = 24\n[time]\nopen = 6\nstop = 9\n"
           "[fill]\nrate = 60\ninitial_speed = 2\n"
           "[measure]\nstatic_window = [-0.5, 0]\ndynamic_window = [0.5, 1.5]\n"
           "[output]\nsnapshot_interval = 1.5\nsnapshot_csv = true\ncontact_csv = true\ntimeseries_interval = 0.05\n";
  return "[simulation]\ndimension = 3\nseed = 5\n[particles]\ncount = 150\n"
         "[hopper]\ndiameter = 7\norifice = 4\nheight = 14\n[time]\nopen = 3\nstop = 5\n"
         "[fill]\nrate = 150\ninitial_speed = 3\n"
         "[measure]\nstatic_window = [-0.5, 0]\ndynamic_window = [0.5, 1.5]\n"
         "[output]\nsnapshot_interval = 1\nsnapshot_csv = true\ncontact_csv = true\ntimeseries_interval = 0.05\n";
}

using test_support::own_test_directory;
using test_support::read_file;

// Every output file, and summary.json without its wall-clock parts; the resumed run says it was.
void expect_same_outputs(const fs::path& expected, const fs::path& actual) {
  test_support::expect_same_run_outputs(expected, actual, true);
  auto b = nlohmann::json::parse(read_file(actual / "summary.json"));
  EXPECT_EQ(b["status"], "finished");
  EXPECT_TRUE(b.contains("resumed_at"));
  EXPECT_FALSE(fs::exists(actual / "checkpoint.bin")) << "a finished run leaves no checkpoint";
}

// Stops the run after `steps` more steps, as a signal would.
using hopperdem::test_support::after_steps;

class Resume : public ::testing::TestWithParam<int> {
protected:
  void SetUp() override { dir_ = own_test_directory(); }

  // The scenario on `threads` threads (part of the saved state), run once without a stop.
  void run_uninterrupted(int threads) {
    fs::remove_all(dir_);
    scenario_ = io::parse_scenario(scenario_text(GetParam()), "resume-test.toml",
                                   {fmt::format("simulation.threads={}", threads)});
    RunOptions options;
    options.output_directory = dir_ / "uninterrupted";
    options.progress = false;
    summary_ = run_scenario(scenario_, options);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Interrupts after each count of steps in turn (each counted from the last resume), then
  // resumes to the end.
  fs::path interrupted_run(const std::vector<std::uint64_t>& interruptions, const std::string& name) {
    RunOptions options;
    options.output_directory = dir_ / name;
    options.progress = false;
    options.interrupted = after_steps(interruptions[0]);
    auto summary = run_scenario(scenario_, options);
    EXPECT_EQ(summary["status"], "interrupted");
    EXPECT_TRUE(fs::exists(options.output_directory / "checkpoint.bin"));
    EXPECT_EQ(nlohmann::json::parse(read_file(options.output_directory / "summary.json"))["status"], "interrupted");
    for (std::size_t k = 1; k < interruptions.size(); ++k) {
      options.interrupted = after_steps(interruptions[k]);
      EXPECT_EQ(resume_run(options)["status"], "interrupted");
    }
    options.interrupted = nullptr;
    EXPECT_EQ(resume_run(options)["status"], "finished");
    return options.output_directory;
  }

  std::uint64_t step_at(double time) const { return static_cast<std::uint64_t>(std::llround(time / scenario_.settings.step)); }

  fs::path dir_;
  io::Scenario scenario_;
  nlohmann::ordered_json summary_;
};

TEST_P(Resume, InEachPhaseAndAtEachBoundaryIsBitIdentical) {
  run_uninterrupted(1);
  const double fill_end = summary_["phases"]["fill_end"].get<double>();
  const double open = scenario_.settings.open;
  ASSERT_GT(fill_end, 0.5);
  ASSERT_LT(fill_end, open - 0.5);
  const struct {
    const char* name;
    std::uint64_t step;
  } cases[] = {
      {"filling", step_at(0.5 * fill_end)},
      {"last_filling_step", step_at(fill_end) - 1},
      {"first_settling_step", step_at(fill_end)},
      {"before_opening", step_at(open) - 1},
      {"at_opening", step_at(open)},
      {"discharging", step_at(open + 1.0)},  // inside the dynamic wall-stress window
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    expect_same_outputs(dir_ / "uninterrupted", interrupted_run({c.step}, c.name));
  }
}

TEST_P(Resume, InterruptedAgainAndAgainOnTwoThreadsIsBitIdentical) {
  run_uninterrupted(2);
  const std::uint64_t total = step_at(scenario_.settings.stop);
  expect_same_outputs(dir_ / "uninterrupted", interrupted_run({total / 5, total / 4, 1, total / 3}, "repeated"));
}

INSTANTIATE_TEST_SUITE_P(Dimensions, Resume, ::testing::Values(2, 3),
                         [](const auto& info) { return std::to_string(info.param) + "D"; });
INSTANTIATE_TEST_SUITE_P(Mesh, Resume, ::testing::Values(kSlidingGate),
                         [](const auto&) { return std::string("SlidingGate"); });
INSTANTIATE_TEST_SUITE_P(Rolling, Resume, ::testing::Values(kRollingSpring),
                         [](const auto&) { return std::string("RollingSpring"); });
INSTANTIATE_TEST_SUITE_P(Periodic, Resume, ::testing::Values(kPeriodicSlot),
                         [](const auto&) { return std::string("Slot"); });
INSTANTIATE_TEST_SUITE_P(MovingWalls, Resume, ::testing::Values(kMovingWalls),
                         [](const auto&) { return std::string("MovingWalls"); });
INSTANTIATE_TEST_SUITE_P(Chute, Resume, ::testing::Values(kChute),
                         [](const auto&) { return std::string("RoughBase"); });
INSTANTIATE_TEST_SUITE_P(Mixed, Resume, ::testing::Values(kMixed),
                         [](const auto&) { return std::string("Precision"); });
INSTANTIATE_TEST_SUITE_P(Cohesion, Resume, ::testing::Values(kLiquidBridges, kJkr),
                         [](const auto& info) { return std::string(info.param == kJkr ? "Jkr" : "LiquidBridges"); });

// A run resumes in the precision it started in: asked for the other, it is refused, naming both.
TEST(ResumePrecision, TheOtherPrecisionIsRefused) {
  const fs::path dir = own_test_directory();
  RunOptions options;
  options.output_directory = dir / "mixed";
  options.progress = false;
  options.interrupted = after_steps(200);
  EXPECT_EQ(run_scenario(io::parse_scenario(scenario_text(kMixed), "mixed.toml"), options)["status"], "interrupted");
  options.interrupted = after_steps(1);
  options.precision = "double";
  try {
    resume_run(options);
    ADD_FAILURE() << "resumed in double";
  } catch (const CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find("is of a run in mixed precision: it goes on only in mixed (asked: double)"),
              std::string::npos)
        << e.what();
  }
  options.precision = "mixed";
  EXPECT_EQ(resume_run(options)["status"], "interrupted");
  fs::remove_all(dir);
}

class DamagedCheckpoint : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = own_test_directory();
    fs::remove_all(dir_);
    scenario_ = io::parse_scenario(scenario_text(2), "damaged-test.toml", {"simulation.threads=1"});
    options_.output_directory = dir_;
    options_.progress = false;
    options_.interrupted = after_steps(2500);
    run_scenario(scenario_, options_);
    options_.interrupted = nullptr;
    good_ = read_file(dir_ / "checkpoint.bin");
    ASSERT_GT(good_.size(), 1000u);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Resuming from `bytes` fails with a CheckpointError whose message holds `fragment`.
  void expect_refused(const std::string& bytes, const std::string& fragment) {
    std::ofstream(dir_ / "checkpoint.bin", std::ios::binary | std::ios::trunc) << bytes;
    try {
      resume_run(options_);
      ADD_FAILURE() << "resumed from a damaged checkpoint (expected: " << fragment << ")";
    } catch (const CheckpointError& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("checkpoint"), std::string::npos) << e.what();
    }
  }

  fs::path dir_;
  io::Scenario scenario_;
  RunOptions options_;
  std::string good_;
};

TEST_F(DamagedCheckpoint, TruncatedAnywhere) {
  for (std::size_t length : {std::size_t{0}, std::size_t{5}, std::size_t{20}, good_.size() / 2, good_.size() - 1})
    expect_refused(good_.substr(0, length), length < 8 ? "not a hopperdem checkpoint" : "truncated");
}

TEST_F(DamagedCheckpoint, OneFlippedBitFailsTheChecksum) {
  for (std::size_t at : {std::size_t{40}, good_.size() / 3, good_.size() - 1}) {
    std::string bytes = good_;
    bytes[at] ^= 0x10;
    expect_refused(bytes, "checksum");
  }
}

TEST_F(DamagedCheckpoint, ForeignFileOrOtherFormatVersion) {
  expect_refused(std::string(4000, 'x'), "not a hopperdem checkpoint");
  std::string other_version = good_;
  other_version[8] = static_cast<char>(io::kCheckpointFormatVersion + 1);  // the version follows the 8 magic bytes
  expect_refused(other_version, fmt::format("format version {}", io::kCheckpointFormatVersion + 1));
  expect_refused(good_ + "tail", "after its end");
}

TEST_F(DamagedCheckpoint, DamagedDataWithAValidChecksum) {
  // Payload bytes changed and the checksum recomputed (as a bug or a hand edit would): the
  // reader's own checks catch lengths and ranges.
  const io::CheckpointFile file = io::decode_checkpoint(good_, "good");
  std::string payload(file.payload());
  expect_refused(io::encode_checkpoint(2, payload.substr(0, payload.size() / 2)), "damaged");
  expect_refused(io::encode_checkpoint(2, payload + "x"), "after the end");
  expect_refused(io::encode_checkpoint(3, payload), "another dimension");
  // The payload opens with the writing program's version (length, then text).
  std::string other_program = payload;
  const std::string version = HOPPERDEM_VERSION;
  ASSERT_EQ(other_program.substr(8, version.size()), version);
  other_program.replace(8, version.size(), std::string(version.size(), '9'));
  expect_refused(io::encode_checkpoint(2, other_program), "was written by hopperdem 9");
}

TEST_F(DamagedCheckpoint, MissingOrFinished) {
  auto expect_message = [&](const std::string& fragment) {
    try {
      resume_run(options_);
      ADD_FAILURE() << "resumed without a checkpoint";
    } catch (const CheckpointError& e) {
      EXPECT_NE(std::string(e.what()).find("no checkpoint.bin: " + fragment), std::string::npos) << e.what();
    }
  };
  EXPECT_EQ(resume_run(options_)["status"], "finished");
  expect_message("the run there has finished");
  std::ofstream(dir_ / "summary.json") << R"({"status": "interrupted"})";
  expect_message("the interrupted run's checkpoint has been removed");
  fs::remove(dir_ / "summary.json");
  expect_message("it holds no resumable run");
}

// The file is written as its payload is made: in pieces of at most ArchiveWriter::kPiece bytes
// (a field larger than that goes through alone), and the file is the one the whole payload in
// memory would make. A writer that never finishes leaves nothing behind.
TEST(CheckpointWriter, StreamsThePayloadInPiecesIntoTheSameFile) {
  const fs::path dir = own_test_directory();
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::vector<double> large(3 * io::ArchiveWriter::kPiece / sizeof(double) + 7, 0.5);
  auto save = [&](io::ArchiveWriter& archive) {
    archive(std::string("a string first"));
    for (std::uint64_t k = 0; k < 200000; ++k) archive(k);  // 1.6 MB of small values
    archive(large);
    archive(std::int32_t{-3});
  };
  io::ArchiveWriter in_memory;
  save(in_memory);
  std::vector<std::size_t> pieces;
  {
    io::CheckpointWriter file(dir / "checkpoint.bin", 3);
    io::ArchiveWriter streamed([&](std::string_view piece) {
      pieces.push_back(piece.size());
      file.append(piece);
    });
    save(streamed);
    streamed.flush();
    EXPECT_EQ(streamed.bytes_saved(), in_memory.bytes().size());
    EXPECT_TRUE(streamed.bytes().empty());
    file.finish();
  }
  EXPECT_EQ(read_file(dir / "checkpoint.bin"), io::encode_checkpoint(3, in_memory.bytes()));
  EXPECT_EQ(io::read_checkpoint(dir / "checkpoint.bin").payload(), in_memory.bytes());
  ASSERT_GE(pieces.size(), 3u);
  for (const std::size_t piece : pieces)
    EXPECT_TRUE(piece <= io::ArchiveWriter::kPiece || piece == large.size() * sizeof(double)) << piece;

  { io::CheckpointWriter unfinished(dir / "unfinished.bin", 3); unfinished.append("some bytes"); }
  EXPECT_FALSE(fs::exists(dir / "unfinished.bin"));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1) << "a temporary was left";
  fs::remove_all(dir);
}

}  // namespace
}  // namespace hopperdem
