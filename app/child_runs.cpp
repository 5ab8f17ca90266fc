#include "child_runs.hpp"

#include <fmt/format.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>

#include "hopperdem/measure/theory.hpp"
#include "hopperdem/parallel/threads.hpp"
#include "hopperdem/session/run.hpp"

extern char** environ;

namespace hopperdem::app {

namespace fs = std::filesystem;

void run_all(const std::vector<Job>& all, const ChildRunOptions& options, const fs::path& self,
             const fs::path& scenarios) {
  using Clock = std::chrono::steady_clock;
  std::map<pid_t, std::pair<const Job*, Clock::time_point>> running;
  std::size_t next = 0, done = 0;
  const std::size_t total = all.size();
  // A run, or with --reuse the resumption of an interrupted one (its checkpoint holds the rest).
  auto launch = [&](const Job& job, bool resume) {
    fs::create_directories(job.directory.parent_path());
    std::vector<std::string> args = {self.string(), "run", (scenarios / job.spec.scenario).string(), "--out",
                                     job.directory.string(), "--quiet"};
    if (resume) args = {self.string(), "resume", job.directory.string(), "--quiet"};
    if (!options.plots) args.push_back("--no-plot");
    if (!resume) {
      // Side-by-side runs share the cores instead of each taking all of them.
      args.push_back("--set");
      args.push_back(fmt::format("simulation.threads={}", std::max(1, resolve_threads(0) / options.jobs)));
      for (const auto& o : job.spec.overrides) {
        args.push_back("--set");
        args.push_back(o);
      }
    }
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    const std::string log = job.directory.string() + ".log";
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
    pid_t pid = 0;
    if (posix_spawn(&pid, self.c_str(), &actions, nullptr, argv.data(), environ) != 0)
      throw std::runtime_error("cannot start " + self.string());
    posix_spawn_file_actions_destroy(&actions);
    running[pid] = {&job, Clock::now()};
    std::cout << fmt::format("  {}  {}\n", resume ? "resumed" : "started", job.spec.name) << std::flush;
  };
  while (done < total) {
    while (next < total && static_cast<int>(running.size()) < options.jobs) {
      const Job& job = all[next++];
      const std::string status = options.reuse ? run_status(job.directory) : "";
      if (status == "finished") {
        ++done;
        std::cout << fmt::format("[{}/{}] {} (kept from an earlier run)\n", done, total, job.spec.name);
        continue;
      }
      launch(job, status == "interrupted" && fs::exists(job.directory / "checkpoint.bin"));
    }
    if (running.empty()) continue;
    int status = 0;
    const pid_t pid = waitpid(-1, &status, 0);
    auto it = running.find(pid);
    if (it == running.end()) continue;
    const Job& job = *it->second.first;
    const double seconds = std::chrono::duration<double>(Clock::now() - it->second.second).count();
    running.erase(it);
    ++done;
    const bool ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
    std::cout << fmt::format("[{}/{}] {} {} in {:.0f} s{}\n", done, total, job.spec.name, ok ? "finished" : "FAILED",
                             seconds, ok ? "" : " (see " + job.directory.string() + ".log)")
              << std::flush;
  }
}

Summaries load_summaries(const std::vector<Job>& jobs) {
  Summaries s;
  for (const auto& job : jobs) {
    std::ifstream in(job.directory / "summary.json");
    nlohmann::json summary = nlohmann::json::parse(in, nullptr, false);
    // An interrupted run's measurements are partial: its figure is reported as missing.
    if (summary.is_object() && summary.value("status", "") == "finished") s[job.spec.name] = std::move(summary);
  }
  return s;
}

std::optional<double> number(const Summaries& s, const std::string& run, const std::string& path) {
  auto it = s.find(run);
  if (it == s.end()) return std::nullopt;
  const nlohmann::json* node = &it->second;
  std::stringstream parts(path);
  for (std::string key; std::getline(parts, key, '.');) {
    if (!node->is_object() || !node->contains(key)) return std::nullopt;
    node = &(*node)[key];
  }
  if (!node->is_number()) return std::nullopt;
  return node->get<double>();
}

// Beverloo × Rose & Tanaka with the run's overlap-corrected solid fraction in the region
// (SPEC §6, the paper's choice), from the summary's measurements and constants.
std::optional<double> beverloo(const Summaries& s, const std::string& run) {
  const auto fraction = number(s, run, "measurement.packing.overlap_corrected");
  const auto dimension = number(s, run, "dimension"), orifice = number(s, run, "hopper.orifice");
  const auto coefficient = number(s, run, "theory.beverloo.coefficient"), k = number(s, run, "theory.beverloo.k");
  const auto diameter = number(s, run, "theory.beverloo.mean_diameter");
  if (!fraction || !dimension || !orifice || !coefficient || !k || !diameter) return std::nullopt;
  const int d = static_cast<int>(*dimension);
  return theory::beverloo_rate(d, *coefficient, *fraction * theory::particle_density(d), *orifice, *k, *diameter) *
         number(s, run, "theory.rose_tanaka_factor").value_or(1.0);
}

}  // namespace hopperdem::app
