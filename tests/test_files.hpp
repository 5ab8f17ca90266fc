#pragma once
// File helpers shared by the tests.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <numbers>
#include <string>

namespace hopperdem::test_support {

// Stops a run after `steps` steps, as a signal would (RunOptions::interrupted).
inline std::function<bool()> after_steps(std::uint64_t steps) {
  return [steps, count = std::uint64_t{0}]() mutable { return ++count >= steps; };
}

inline double tangent(double degrees) { return std::tan(degrees * std::numbers::pi / 180.0); }

// The whole file, byte for byte ("" if it cannot be read).
inline std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A folder of the running test's own, named after its suite, name and process: ctest runs the
// tests side by side.
inline std::filesystem::path own_test_directory() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = std::string("hopperdem_") + info->test_suite_name() + "_" + info->name();
  for (char& c : name)
    if (c == '/') c = '_';  // parameterised tests
  return std::filesystem::temp_directory_path() / (name + "_" + std::to_string(::getpid()));
}

// Two runs' outputs byte for byte: every file `actual` holds is in `expected` with the same
// bytes (and, when `complete`, the other way round), and summary.json's contents but for
// wall-clock figures, the resume's time and the thread count. Not run.log: its report has the
// wall-clock speed, and a resumed run's says where it was interrupted.
inline void expect_same_run_outputs(const std::filesystem::path& expected, const std::filesystem::path& actual,
                                    bool complete) {
  namespace fs = std::filesystem;
  auto compared = [](const fs::path& relative) {
    return relative != "summary.json" && relative != "run.json" && relative != "checkpoint.bin" && relative != "run.log";
  };
  std::size_t files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(actual)) {
    const fs::path relative = fs::relative(entry.path(), actual);
    if (!entry.is_regular_file() || !compared(relative)) continue;
    ++files;
    EXPECT_TRUE(read_file(entry.path()) == read_file(expected / relative)) << relative << " differs";
  }
  EXPECT_GT(files, 3u);
  if (complete) {
    for (const auto& entry : fs::recursive_directory_iterator(expected)) {
      const fs::path relative = fs::relative(entry.path(), expected);
      if (entry.is_regular_file() && compared(relative)) {
        EXPECT_TRUE(fs::exists(actual / relative)) << relative << " is missing";
      }
    }
  }
  auto a = nlohmann::json::parse(read_file(expected / "summary.json"));
  auto b = nlohmann::json::parse(read_file(actual / "summary.json"));
  for (auto* s : {&a, &b}) {
    s->erase("performance");
    s->erase("resumed_at");
    if (s->contains("parallel")) (*s)["parallel"].erase("threads_per_rank");
  }
  EXPECT_EQ(a.dump(1), b.dump(1));
}

}  // namespace hopperdem::test_support
