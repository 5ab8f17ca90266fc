// Tests for the I/O layer: particle CSV parsing and its error messages, atomic writes, and
// the VTK/CSV snapshot writers.
#include <sys/resource.h>
#include <unistd.h>

#include <array>
#include <bit>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <gtest/gtest.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>

#include "hopperdem/io/atomic_file.hpp"
#include "hopperdem/errors.hpp"
#include "hopperdem/io/particle_csv.hpp"
#include "hopperdem/session/scenario.hpp"
#include "hopperdem/io/vtk.hpp"
#include "hopperdem/session/run.hpp"
#include "hopperdem/session/run_files.hpp"
#include "test_files.hpp"

namespace hopperdem::io {
namespace {

namespace fs = std::filesystem;

using hopperdem::test_support::read_file;

void write_text(const fs::path& path, const std::string& contents) {
  std::ofstream(path, std::ios::binary) << contents;
}

std::vector<std::string> names_in(const fs::path& dir) {
  std::vector<std::string> names;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir)) {
    names.push_back(entry.path().filename().string());
  }
  std::sort(names.begin(), names.end());  // directory order is the file system's
  return names;
}

class IoTest : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = hopperdem::test_support::own_test_directory();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path dir_;
};

// ---- particle CSV ------------------------------------------------------------------------

// Values chosen to break naive formatting: non-terminating binary fractions, signed zero,
// subnormals, extremes.
const std::vector<double> awkward_values = {0.1,
                                            1.0 / 3.0,
                                            -0.0,
                                            5e-324,
                                            2.2250738585072014e-308,
                                            1e300,
                                            -1.7976931348623157e308,
                                            3.14159265358979311,
                                            -2.5e-17,
                                            123456789.123456789,
                                            0.30000000000000004};

bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

struct Particles {
  int dimension;
  std::vector<std::uint64_t> id;
  std::vector<double> position, velocity, angular_velocity, diameter;
  std::vector<std::int32_t> species;

  Particles(int dimension_in, std::size_t count) : dimension(dimension_in) {
    const std::size_t spin = dimension == 2 ? 1 : 3;
    const auto value = [](std::size_t index) {
      return awkward_values[index % awkward_values.size()];
    };
    for (std::size_t particle = 0; particle < count; ++particle) {
      id.push_back(particle == 0 ? std::numeric_limits<std::uint64_t>::max() : 7 * particle);
      for (int axis = 0; axis < dimension; ++axis) {
        position.push_back(value(particle * 5 + static_cast<std::size_t>(axis)));
        velocity.push_back(value(particle * 3 + static_cast<std::size_t>(axis) + 1));
      }
      for (std::size_t axis = 0; axis < spin; ++axis) {
        angular_velocity.push_back(value(particle * 7 + axis + 2));
      }
      // Diameters must stay in (0, 1]; include both ends of that range.
      const double diameters[] = {1.0, 0.1, 5e-324, 1.0 / 3.0, 0.9999999999999999};
      diameter.push_back(diameters[particle % std::size(diameters)]);
      species.push_back(static_cast<std::int32_t>(particle % 3 == 0 ? 65535 : particle % 3));
    }
  }

  SnapshotView view() const {
    return {dimension, id.size(), id, position, velocity, angular_velocity, diameter, species};
  }
};

void expect_round_trip(const fs::path& path, int dimension) {
  const Particles original(dimension, 23);
  write_snapshot_csv(path, original.view());
  const std::vector<ParticleRecord> records = read_particle_csv(path, dimension);

  ASSERT_EQ(records.size(), original.id.size());
  const std::size_t spin = dimension == 2 ? 1 : 3;
  for (std::size_t particle = 0; particle < records.size(); ++particle) {
    const ParticleRecord& record = records[particle];
    SCOPED_TRACE("particle " + std::to_string(particle));
    EXPECT_EQ(record.id, original.id[particle]);
    EXPECT_TRUE(same_bits(record.diameter, original.diameter[particle]));
    EXPECT_EQ(record.species, original.species[particle]);
    for (int axis = 0; axis < dimension; ++axis) {
      const std::size_t index = particle * static_cast<std::size_t>(dimension) + axis;
      EXPECT_TRUE(same_bits(record.position[axis], original.position[index]));
      EXPECT_TRUE(same_bits(record.velocity[axis], original.velocity[index]));
    }
    for (std::size_t axis = 0; axis < spin; ++axis) {
      EXPECT_TRUE(same_bits(record.angular_velocity[axis],
                            original.angular_velocity[particle * spin + axis]));
    }
  }
}

TEST_F(IoTest, SnapshotCsvRoundTripsBitwiseIn2D) { expect_round_trip(dir_ / "p2.csv", 2); }

TEST_F(IoTest, SnapshotCsvRoundTripsBitwiseIn3D) { expect_round_trip(dir_ / "p3.csv", 3); }

TEST_F(IoTest, ReaderMatchesColumnsByNameAndSkipsCommentsAndBlanks) {
  const fs::path path = dir_ / "particles.csv";
  write_text(path,
             "# made by hand\n"
             "\n"
             " diameter , omega,vy,vx,y,x,id\r\n"
             "   \n"
             "0.5, 3, 4, 5, 6, 7, 42\r\n"
             "# a comment between rows\n"
             "1,0,0,0,0,-1e-3,43");
  const std::vector<ParticleRecord> records = read_particle_csv(path, 2);
  ASSERT_EQ(records.size(), 2u);
  EXPECT_EQ(records[0].id, 42u);
  EXPECT_EQ(records[0].position[0], 7.0);
  EXPECT_EQ(records[0].position[1], 6.0);
  EXPECT_EQ(records[0].velocity[0], 5.0);
  EXPECT_EQ(records[0].velocity[1], 4.0);
  EXPECT_EQ(records[0].angular_velocity[0], 3.0);
  EXPECT_EQ(records[0].diameter, 0.5);
  EXPECT_EQ(records[0].species, 0);  // no species column: one species
  EXPECT_EQ(records[1].id, 43u);
  EXPECT_EQ(records[1].position[0], -1e-3);
}

// Writes `contents` to particles.csv and expects an InputError whose message has every piece.
void expect_input_error(const fs::path& dir, const std::string& contents, int dimension,
                        const std::vector<std::string>& pieces) {
  const fs::path path = dir / "particles.csv";
  write_text(path, contents);
  try {
    read_particle_csv(path, dimension);
    ADD_FAILURE() << "no InputError for:\n" << contents;
  } catch (const InputError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find(path.string()), std::string::npos) << message;
    for (const std::string& piece : pieces) {
      EXPECT_NE(message.find(piece), std::string::npos) << "'" << piece << "' not in: " << message;
    }
  }
}

const std::string header_2d = "id,x,y,vx,vy,omega,diameter\n";

TEST_F(IoTest, DiameterOutsideUnitIntervalNamesLineColumnValueAndRange) {
  const std::string rows = "1,0,0,0,0,0,0.5\n2,0,0,0,0,0,0.5\n";
  for (const std::string value : {"-1", "0", "1.5", "1.0000000000000002"}) {
    expect_input_error(
        dir_, "# comment\n" + header_2d + rows + "3,0,0,0,0,0," + value + "\n", 2,
        {"particles.csv:5:", "column 'diameter'", "value '" + value + "'", "must be in (0, 1]"});
  }
}

TEST_F(IoTest, UnparsableNumberNamesLineColumnAndValue) {
  for (const std::string value : {"abc", "1.5x", "", "1,5", "0x10"}) {
    // "1,5" splits into two fields; the others are bad numbers in column 'vx'.
    const std::string row = "1,0,0," + value + ",0,0,1\n";
    if (value == "1,5") {
      expect_input_error(dir_, header_2d + row, 2,
                         {"particles.csv:2:", "found 8 values, expected 7"});
    } else {
      expect_input_error(dir_, header_2d + row, 2,
                         {"particles.csv:2:", "column 'vx'", "value '" + value + "'", "finite"});
    }
  }
}

TEST_F(IoTest, NonFiniteNumberIsRejected) {
  for (const std::string value : {"nan", "inf", "-inf", "infinity", "1e400"}) {
    expect_input_error(dir_, header_2d + "1,0," + value + ",0,0,0,1\n", 2,
                       {"particles.csv:2:", "column 'y'", "value '" + value + "'", "finite"});
  }
}

TEST_F(IoTest, BadIdIsRejected) {
  for (const std::string value : {"-3", "1.5", "18446744073709551616"}) {
    expect_input_error(
        dir_, header_2d + value + ",0,0,0,0,0,1\n", 2,
        {"particles.csv:2:", "column 'id'", "value '" + value + "'", "whole number"});
  }
}

TEST_F(IoTest, DuplicateIdNamesBothLines) {
  expect_input_error(dir_, header_2d + "4,0,0,0,0,0,1\n5,0,0,0,0,0,1\n\n4,1,1,0,0,0,1\n", 2,
                     {"particles.csv:5:", "column 'id'", "value '4'", "line 2"});
}

TEST_F(IoTest, WrongFieldCountNamesLine) {
  expect_input_error(dir_, header_2d + "1,0,0,0,0,0,1\n2,0,0,0,0,1\n", 2,
                     {"particles.csv:3:", "found 6 values, expected 7", "header on line 1"});
}

TEST_F(IoTest, MissingColumnsAreListed) {
  expect_input_error(
      dir_, "id,x,y,vx,vy,wx,wy,wz,diameter\n1,0,0,0,0,0,0,0,1\n", 3,
      {"particles.csv:1:", "missing column(s) 'z', 'vz'", "id,x,y,z,vx,vy,vz,wx,wy,wz,diameter"});
}

TEST_F(IoTest, UnknownColumnListsAllowedNames) {
  expect_input_error(dir_, "\nid,x,y,z,vx,vy,omega,diameter\n1,0,0,0,0,0,0,1\n", 2,
                     {"particles.csv:2:", "unknown column 'z'", "id,x,y,vx,vy,omega,diameter"});
}

TEST_F(IoTest, RepeatedColumnIsRejected) {
  expect_input_error(dir_, "id,x,y,vx,vy,omega,diameter,x\n", 2,
                     {"particles.csv:1:", "column 'x' appears twice"});
}

TEST_F(IoTest, FileWithoutRowsIsRejected) {
  expect_input_error(dir_, "# only a comment\n" + header_2d + "\n# nothing else\n", 2,
                     {"no particle rows", "line 2"});
  expect_input_error(dir_, "", 2, {"no header line", "id,x,y,vx,vy,omega,diameter"});
}

TEST_F(IoTest, UnreadableFileNamesPathAndReason) {
  const fs::path missing = dir_ / "absent.csv";
  try {
    read_particle_csv(missing, 2);
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("cannot read particle file '" + missing.string() + "'"),
              std::string::npos)
        << message;
    EXPECT_NE(message.find(std::strerror(ENOENT)), std::string::npos) << message;
  }
  // A folder opens but cannot be read.
  EXPECT_THROW(read_particle_csv(dir_, 2), InputError);
}

// ---- atomic writes -----------------------------------------------------------------------

TEST_F(IoTest, AtomicWriteReplacesContentsAndLeavesNoTemporary) {
  const fs::path path = dir_ / "out.txt";
  write_file_atomically(path, "first version, longer than the second\n");
  write_file_atomically(path, "second\n");
  EXPECT_EQ(read_file(path), "second\n");
  EXPECT_EQ(names_in(dir_), std::vector<std::string>{"out.txt"});
}

// Tests run as root, which ignores permissions, so a path below a regular file is the
// reliable way to make a write fail.
TEST_F(IoTest, AtomicWriteBelowAFileThrowsOutputErrorNamingPath) {
  const fs::path blocker = dir_ / "plain_file";
  write_text(blocker, "x");
  const fs::path path = blocker / "x";
  try {
    write_file_atomically(path, "data");
    ADD_FAILURE() << "no OutputError";
  } catch (const OutputError& error) {
    EXPECT_NE(std::string(error.what()).find("cannot write '" + path.string() + "'"),
              std::string::npos)
        << error.what();
  }
}

TEST_F(IoTest, FailedRenameRemovesTemporary) {
  const fs::path path = dir_ / "target";
  fs::create_directories(path / "occupied");  // a non-empty folder cannot be renamed over
  EXPECT_THROW(write_file_atomically(path, "data"), OutputError);
  EXPECT_EQ(names_in(dir_), std::vector<std::string>{"target"});
}

// What a killed writer leaves (NAME.tmp.PID) goes; every other name stays.
TEST_F(IoTest, StaleTemporariesAreRemovedAndNothingElse) {
  for (const char* name : {"a.csv.tmp.123", "b.tmp.csv", "c.tmp.", "d.csv", "e.tmp.12x"}) std::ofstream(dir_ / name) << "x";
  remove_stale_temporaries(dir_);
  EXPECT_EQ(names_in(dir_), (std::vector<std::string>{"b.tmp.csv", "c.tmp.", "d.csv", "e.tmp.12x"}));
}

// A file size limit makes write() stop part way, like a full disk does.
TEST_F(IoTest, ShortWriteThrowsAndRemovesTemporary) {
  rlimit original{};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &original), 0);
  const auto previous_handler = std::signal(SIGXFSZ, SIG_IGN);
  rlimit limited = original;
  limited.rlim_cur = 4096;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &limited), 0);

  const fs::path path = dir_ / "big.bin";
  std::string message;
  try {
    write_file_atomically(path, std::string(1 << 20, 'x'));
  } catch (const OutputError& error) {
    message = error.what();
  }
  ::setrlimit(RLIMIT_FSIZE, &original);
  std::signal(SIGXFSZ, previous_handler);

  EXPECT_NE(message.find("cannot write '" + path.string() + "'"), std::string::npos) << message;
  EXPECT_NE(message.find(std::strerror(EFBIG)), std::string::npos) << message;
  EXPECT_TRUE(names_in(dir_).empty());
}

TEST_F(IoTest, PrepareOutputDirectoryCreatesFolderAndLeavesItEmpty) {
  const fs::path out = dir_ / "a" / "b" / "out";
  prepare_output_directory(out);
  EXPECT_TRUE(fs::is_directory(out));
  EXPECT_TRUE(names_in(out).empty());
  prepare_output_directory(out);  // an existing folder is fine
}

TEST_F(IoTest, PrepareOutputDirectoryBelowAFileThrows) {
  const fs::path blocker = dir_ / "plain_file";
  write_text(blocker, "x");
  for (const fs::path& out : {blocker / "out", blocker}) {
    try {
      prepare_output_directory(out);
      ADD_FAILURE() << "no OutputError for " << out;
    } catch (const OutputError& error) {
      EXPECT_NE(
          std::string(error.what()).find("output folder '" + out.string() + "' cannot be written"),
          std::string::npos)
          << error.what();
    }
  }
}

// ---- VTK ---------------------------------------------------------------------------------

std::string base64_decode(std::string_view text) {
  const std::string_view alphabet =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string bytes;
  std::uint32_t bits = 0;
  int bit_count = 0;
  for (const char character : text) {
    if (character == '=') break;
    const std::size_t value = alphabet.find(character);
    if (value == std::string_view::npos) throw std::runtime_error("bad base64");
    bits = bits << 6 | static_cast<std::uint32_t>(value);
    bit_count += 6;
    if (bit_count >= 8) {
      bit_count -= 8;
      bytes += static_cast<char>(bits >> bit_count & 0xff);
    }
  }
  return bytes;
}

std::uint64_t little_endian_word(const std::string& bytes, std::size_t offset) {
  std::uint64_t word = 0;
  for (int byte = 7; byte >= 0; --byte) {
    word =
        word << 8 | static_cast<unsigned char>(bytes.at(offset + static_cast<std::size_t>(byte)));
  }
  return word;
}

// Decodes the named inline DataArray: checks the byte-count header and returns the words.
std::vector<std::uint64_t> data_array_words(const std::string& xml, const std::string& name) {
  const std::size_t tag = xml.find("Name=\"" + name + "\"");
  EXPECT_NE(tag, std::string::npos) << name;
  if (tag == std::string::npos) return {};
  const std::size_t start = xml.find('>', tag) + 1;
  const std::string bytes =
      base64_decode(std::string_view(xml).substr(start, xml.find("</DataArray>", start) - start));
  const std::uint64_t byte_count = little_endian_word(bytes, 0);
  EXPECT_EQ(byte_count, bytes.size() - 8) << name;
  std::vector<std::uint64_t> words;
  for (std::size_t offset = 8; offset + 8 <= bytes.size(); offset += 8) {
    words.push_back(little_endian_word(bytes, offset));
  }
  return words;
}

std::vector<double> data_array_doubles(const std::string& xml, const std::string& name) {
  std::vector<double> values;
  for (const std::uint64_t word : data_array_words(xml, name))
    values.push_back(std::bit_cast<double>(word));
  return values;
}

TEST_F(IoTest, VtpStoresPointsAndArraysIn2D) {
  const std::vector<std::uint64_t> id = {10, 11, 12};
  const std::vector<double> position = {0.1, 0.2, 1.5, -2.5, 1e-300, 7.0};
  const std::vector<double> velocity = {1, 2, 3, 4, 5, 6};
  const std::vector<double> omega = {0.5, -0.5, 9};
  const std::vector<double> diameter = {1.0, 0.5, 0.25};
  const std::vector<std::int32_t> species = {0, 1, 2};
  const fs::path path = dir_ / "snap.vtp";
  write_vtp(path, {2, 3, id, position, velocity, omega, diameter, species});

  const std::string xml = read_file(path);
  EXPECT_NE(xml.find("<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" "
                     "header_type=\"UInt64\">"),
            std::string::npos);
  EXPECT_NE(xml.find("NumberOfPoints=\"3\" NumberOfVerts=\"3\""), std::string::npos);
  EXPECT_EQ(data_array_doubles(xml, "Points"),
            (std::vector<double>{0.1, 0.2, 0, 1.5, -2.5, 0, 1e-300, 7.0, 0}));
  EXPECT_EQ(data_array_words(xml, "id"), id);
  EXPECT_EQ(data_array_words(xml, "species"), (std::vector<std::uint64_t>{0, 1, 2}));
  EXPECT_EQ(data_array_doubles(xml, "diameter"), diameter);
  EXPECT_EQ(data_array_doubles(xml, "radius"), (std::vector<double>{0.5, 0.25, 0.125}));
  EXPECT_EQ(data_array_doubles(xml, "velocity"), (std::vector<double>{1, 2, 0, 3, 4, 0, 5, 6, 0}));
  EXPECT_EQ(data_array_doubles(xml, "angular_velocity"),
            (std::vector<double>{0, 0, 0.5, 0, 0, -0.5, 0, 0, 9}));
  EXPECT_EQ(data_array_words(xml, "connectivity"), (std::vector<std::uint64_t>{0, 1, 2}));
  EXPECT_EQ(data_array_words(xml, "offsets"), (std::vector<std::uint64_t>{1, 2, 3}));
  EXPECT_EQ(names_in(dir_), std::vector<std::string>{"snap.vtp"});
}

TEST_F(IoTest, VtpStoresPointsIn3D) {
  // Two particles: base64 padding differs with the byte count, so also cover a size that is
  // not a multiple of three bytes (8 + 48 = 56 bytes).
  const Particles particles(3, 2);
  const fs::path path = dir_ / "snap3.vtp";
  write_vtp(path, particles.view());
  const std::string xml = read_file(path);
  const std::vector<double> points = data_array_doubles(xml, "Points");
  ASSERT_EQ(points.size(), particles.position.size());
  for (std::size_t index = 0; index < points.size(); ++index) {
    EXPECT_TRUE(same_bits(points[index], particles.position[index])) << index;
  }
  const std::vector<double> spin = data_array_doubles(xml, "angular_velocity");
  ASSERT_EQ(spin.size(), particles.angular_velocity.size());
  for (std::size_t index = 0; index < spin.size(); ++index) {
    EXPECT_TRUE(same_bits(spin[index], particles.angular_velocity[index])) << index;
  }
}

TEST_F(IoTest, VtpWithoutParticlesIsValid) {
  const fs::path path = dir_ / "empty.vtp";
  write_vtp(path, {3, 0, {}, {}, {}, {}, {}, {}});
  const std::string xml = read_file(path);
  EXPECT_NE(xml.find("NumberOfPoints=\"0\""), std::string::npos);
  EXPECT_TRUE(data_array_words(xml, "Points").empty());
  EXPECT_TRUE(data_array_words(xml, "offsets").empty());
  EXPECT_NE(xml.find("</VTKFile>"), std::string::npos);
}

TEST_F(IoTest, SnapshotWithMismatchedArraysIsRejected) {
  const std::vector<std::uint64_t> id = {1, 2};
  const std::vector<double> two = {0, 0};
  EXPECT_THROW(write_vtp(dir_ / "bad.vtp", {2, 2, id, two, two, two, two, {}}), std::invalid_argument);
  EXPECT_TRUE(names_in(dir_).empty());
}

TEST_F(IoTest, PvdListsSnapshotsInOrder) {
  const fs::path path = dir_ / "run.pvd";
  PvdIndex index(path);
  index.add(0.0, "snap_000000.vtp");
  index.add(0.25, "snap_000001.vtp");
  index.add(0.1 + 0.2, "a&b \"quoted\".vtp");

  const std::string xml = read_file(path);
  EXPECT_NE(xml.find("<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">"),
            std::string::npos);
  const std::size_t first =
      xml.find("<DataSet timestep=\"0\" group=\"\" part=\"0\" file=\"snap_000000.vtp\"/>");
  const std::size_t second =
      xml.find("<DataSet timestep=\"0.25\" group=\"\" part=\"0\" file=\"snap_000001.vtp\"/>");
  const std::size_t third = xml.find(
      "<DataSet timestep=\"0.30000000000000004\" group=\"\" part=\"0\" "
      "file=\"a&amp;b &quot;quoted&quot;.vtp\"/>");
  ASSERT_NE(first, std::string::npos) << xml;
  ASSERT_NE(second, std::string::npos) << xml;
  ASSERT_NE(third, std::string::npos) << xml;
  EXPECT_LT(first, second);
  EXPECT_LT(second, third);
  EXPECT_NE(xml.find("</Collection>\n</VTKFile>"), std::string::npos);
  EXPECT_EQ(names_in(dir_), std::vector<std::string>{"run.pvd"});
}

// ---- walls.vtp of the analytic containers ------------------------------------------------

struct WrittenWalls {
  std::size_t lines = 0, polys = 0;
  std::array<double, 3> lower{}, upper{};
};

// Starts the scenario's run (its walls are written before the first step) and reads walls.vtp.
WrittenWalls walls_of(const std::string& scenario_text, const fs::path& out) {
  fs::remove_all(out);
  RunOptions options;
  options.output_directory = out;
  options.progress = false;
  RunSession session(parse_scenario(scenario_text, "walls-test.toml", {}), options);
  const std::string xml = read_file(out / "walls.vtp");
  auto count = [&](const std::string& attribute) {
    const std::size_t at = xml.find(attribute + "=\"") + attribute.size() + 2;
    return static_cast<std::size_t>(std::stoull(xml.substr(at, xml.find('"', at) - at)));
  };
  WrittenWalls walls{count("NumberOfLines"), count("NumberOfPolys")};
  walls.lower.fill(INFINITY);
  walls.upper.fill(-INFINITY);
  const std::vector<double> points = data_array_doubles(xml, "Points");
  for (std::size_t k = 0; k < points.size(); ++k) {
    walls.lower[k % 3] = std::min(walls.lower[k % 3], points[k]);
    walls.upper[k % 3] = std::max(walls.upper[k % 3], points[k]);
  }
  return walls;
}

TEST_F(IoTest, AnalyticContainersWriteTheirWalls) {
  // 2D: the gate, the wedge's two sides and the two vertical walls, as lines at z = 0.
  const WrittenWalls plane = walls_of(
      "[simulation]\ndimension = 2\n[hopper]\ndiameter = 10\norifice = 5\nhalf_angle = 30\nheight = 24\n", dir_ / "2d");
  EXPECT_EQ(plane.lines, 5u);
  EXPECT_EQ(plane.polys, 0u);
  EXPECT_EQ(plane.lower, (std::array<double, 3>{-5.0, 0.0, 0.0}));
  EXPECT_EQ(plane.upper, (std::array<double, 3>{5.0, 24.0, 0.0}));
  // 3D: the cone `hopperdem shape` writes (walls and gate), to the cylinder's top.
  const WrittenWalls cone = walls_of(
      "[simulation]\ndimension = 3\n[hopper]\ndiameter = 7\norifice = 4\nhalf_angle = 30\nheight = 14\n", dir_ / "3d");
  std::size_t triangles = 0;
  for (const MeshSurface& surface : hopper_mesh({7, 4, 30, 14}, 64)) triangles += surface.mesh.triangles.size();
  EXPECT_EQ(cone.polys, triangles);
  EXPECT_EQ(cone.lines, 0u);
  EXPECT_NEAR(cone.lower[0], -3.5, 1e-12);
  EXPECT_NEAR(cone.upper[0], 3.5, 1e-12);
  EXPECT_EQ(cone.lower[2], 0.0);
  EXPECT_EQ(cone.upper[2], 14.0);
  const auto record = nlohmann::json::parse(read_file(dir_ / "3d" / "run.json"))["container"];
  EXPECT_EQ(record["kind"], "hopper");
  EXPECT_EQ(record["orifice_width"], 4.0);
  EXPECT_NEAR(record["transition_height"].get<double>(), 1.5 * std::sqrt(3.0), 1e-12);
  EXPECT_NEAR(record["virtual_apex"].get<double>(), -2.0 * std::sqrt(3.0), 1e-12);
  EXPECT_EQ(record["outline"].back(), nlohmann::json::parse("[3.5, 14.0]"));
  // A 3D box: its floor and four walls.
  const WrittenWalls box = walls_of(
      "[simulation]\ndimension = 3\n[container]\nkind = \"box\"\n[box]\nwidth = 6\ndepth = 4\nheight = 5\n", dir_ / "box");
  EXPECT_GE(box.polys, 10u);
  EXPECT_EQ(box.lower, (std::array<double, 3>{-3.0, -2.0, 0.0}));
  EXPECT_EQ(box.upper, (std::array<double, 3>{3.0, 2.0, 5.0}));
}

// A snapshot's coordination and contact normal force from a step's contact records: a pair's
// contact counts for both particles, a wall's for its own (issue 41: ParaView colours by them).
TEST(SnapshotLoads, EachParticlesContactsAndTheirNormalForces) {
  hopperdem::Particles<2> p;
  for (const ParticleId id : {5u, 7u, 9u}) p.add(id, Vec2{{0.0, 0.0}}, Vec2{}, {}, 1.0);
  auto record = [](bool wall, ParticleId a, std::uint64_t b, double force) {
    ContactRecord<2> r{};
    r.wall = wall;
    r.a = a;
    r.b = b;
    r.elastic_normal = force;
    return r;
  };
  const ContactLoads loads = contact_loads(p, p.size(), {record(false, 5, 7, 2.0), record(true, 9, 3, 1.5),
                                                         record(false, 7, 9, 3.0)});
  EXPECT_EQ(loads.coordination, (std::vector<std::int32_t>{1, 2, 2}));
  EXPECT_EQ(loads.normal_force, (std::vector<double>{2.0, 5.0, 4.5}));
}

// The scenario's text refused with a message that holds every piece.
void expect_refused(const std::string& text, const std::vector<std::string>& pieces) {
  try {
    parse_scenario(text, "slip.toml", {});
    ADD_FAILURE() << "no InputError for:\n" << text;
  } catch (const InputError& error) {
    for (const std::string& piece : pieces) EXPECT_NE(std::string(error.what()).find(piece), std::string::npos) << error.what();
  }
}

// Slips a new user makes (issue 41): a length in metres where sigma is meant, and a model's
// coefficients given without the model, which nothing would read.
TEST(ScenarioSlips, AnOutletNarrowerThanAParticleIsRefused) {
  expect_refused("[hopper]\norifice = 0.006\n", {"hopper.orifice = 0.006 is narrower than the smallest particle",
                                                  "lengths are in sigma"});
  EXPECT_NO_THROW(parse_scenario("[hopper]\norifice = 1.5\n", "slip.toml", {}));
}
TEST(ScenarioSlips, CoefficientsWithoutTheirModelAreWarnedOf) {
  auto warnings = [](const std::string& text) { return parse_scenario(text, "slip.toml", {}).warnings; };
  EXPECT_EQ(warnings("[contact]\nrolling_friction = 0.3\n"),
            std::vector<std::string>{"slip.toml: contact.rolling_friction = 0.3 is read only with contact.rolling = "
                                     "\"constant\" or \"epsd\": this run does not use it"});
  EXPECT_NE(warnings("[contact]\nrolling = \"constant\"\nrolling_friction = 0.1\nrolling_stiffness = 2\n").at(0).find(
                "contact.rolling_stiffness = 2 is read only with contact.rolling = \"epsd\""),
            std::string::npos);
  EXPECT_NE(warnings("[contact]\nwall_surface_energy = 1\n").at(0).find("read only with contact.cohesion = \"jkr\""),
            std::string::npos);
  EXPECT_NE(warnings("[contact]\nlaw = \"hertz\"\ncohesion = \"jkr\"\nsurface_energy = 1\nbridge_volume = 0.01\n")
                .at(0)
                .find("contact.bridge_volume = 0.01 is read only with contact.cohesion = \"liquid_bridge\""),
            std::string::npos);
  EXPECT_TRUE(warnings("[contact]\nrolling = \"epsd\"\nrolling_friction = 0.1\nrolling_stiffness = 2\n").empty());
}

// A scenario written in SI (units.system = "SI") resolves to the settings of the same scenario
// written in reduced units: sigma = 4 mm, 1000 kg/m^3, g = 9.81 m/s^2 (issue 41).
TEST(PhysicalUnits, AScenarioInSiResolvesAsTheSameInReducedUnits) {
  const double d = 0.004, g = 9.81, tau = std::sqrt(d / g);
  const double mass = 1000 * std::numbers::pi / 6 * d * d * d, stress = mass * g / (d * d);
  const std::string units = "[units]\ndiameter = 0.004\ndensity = 1000\n";
  const Scenario reduced = parse_scenario(
      units + "[hopper]\ndiameter = 20\norifice = 6\nheight = 40\n[contact]\nlaw = \"hertz\"\n[contact.hertz]\n"
              "modulus = 50000\n[time]\nstep = 0.001\nopen = 25\nstop = 45\n[fill]\nrate = 300\ninitial_speed = 4\n",
      "reduced.toml", {});
  const Scenario si = parse_scenario(
      units + "system = \"SI\"\n" +
          fmt::format("[hopper]\ndiameter = 0.08\norifice = 0.024\nheight = 0.16\n[contact]\nlaw = \"hertz\"\n"
                      "[contact.hertz]\nmodulus = {:.17g}\n[time]\nstep = {:.17g}\nopen = {:.17g}\nstop = {:.17g}\n"
                      "[fill]\nrate = {:.17g}\ninitial_speed = {:.17g}\n",
                      50000 * stress, 0.001 * tau, 25 * tau, 45 * tau, 300 / tau, 4 * d / tau),
      "si.toml", {});
  EXPECT_TRUE(si.si_input);
  ASSERT_EQ(reduced.resolved.size(), si.resolved.size());
  for (std::size_t k = 0; k < si.resolved.size(); ++k) {
    const auto& [key, value] = si.resolved[k];
    if (const auto* x = std::get_if<double>(&value))
      EXPECT_NEAR(*x, std::get<double>(reduced.resolved[k].second), 1e-12 * std::abs(*x)) << key;
    else
      EXPECT_TRUE(value == reduced.resolved[k].second) << key;  // units.system: "reduced" once resolved
  }
  EXPECT_NEAR(si.settings.hopper.orifice, 6.0, 1e-12);
  EXPECT_NEAR(si.settings.units.mass(), mass, 1e-18);
  // The resolved scenario (run.json's, a checkpoint's) reads back as it is: reduced, once.
  const Scenario again = parse_scenario(resolved_as_toml(si), "resolved.toml", {});
  EXPECT_FALSE(again.si_input);
  EXPECT_TRUE(again.resolved == si.resolved);
  // Without the scales, or in 2D, refused with what is missing.
  expect_refused("[units]\nsystem = \"SI\"\n", {"units.system = \"SI\" needs units.diameter"});
  expect_refused("[simulation]\ndimension = 2\n[units]\nsystem = \"SI\"\ndiameter = 0.004\ndensity = 1000\n",
                 {"is for spheres"});
}

}  // namespace
}  // namespace hopperdem::io
