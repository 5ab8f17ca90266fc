// hopperdem: the command line over the engine.
//   hopperdem run SCENARIO [--out DIR] [--set key.path=value]... [--checkpoint-every X]
//   hopperdem resume RUN_DIR                   go on with an interrupted run from its checkpoint
//   hopperdem check SCENARIO [--set ...]       validate and print the resolved settings
//   hopperdem settings                         reference of every setting (Markdown)
//   hopperdem plot RUN_DIR                     pictures of a run (also at the end of `run`)
//   hopperdem reproduce [--figure ID]...       the paper's figures with a report
//   hopperdem sweep SCENARIO --vary KEY=SPEC... a grid of runs: sweep.csv, fits, pictures
//   hopperdem study clogging SCENARIO --orifice a,b,c [--clogs N]   avalanche statistics
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <signal.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <iostream>
#include <regex>

#include "hopperdem/io/atomic_file.hpp"
#include "hopperdem/errors.hpp"
#include "hopperdem/session/scenario.hpp"
#include "hopperdem/io/stl.hpp"
#include "hopperdem/parallel/communicator.hpp"
#include "hopperdem/session/run.hpp"
#include "clogging_study.hpp"
#include "reproduce.hpp"
#include "sweep.hpp"

namespace {

// Exit codes: 0 finished, 1 bad input, 2 command-line usage (CLI11), 3 run failed, 4 output error,
// 128 + the signal for a run interrupted by SIGINT or SIGTERM (130, 143), as shells report it.
constexpr int kBadInput = 1, kRunFailed = 3, kOutputFailed = 4;

// The one piece of process-wide state: which signal asked the run to stop. The first ends the
// current step and checkpoints; a second exits at once.
volatile std::sig_atomic_t received_signal = 0;

extern "C" void on_stop_signal(int signal_number) {
  if (received_signal != 0) _exit(128 + signal_number);
  received_signal = signal_number;
}

void install_stop_signals() {
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

// --checkpoint-every: a simulated time ("5", "0.5") or a wall-clock time ("30s", "10m", "2h");
// "0" or "off": only on interruption.
hopperdem::CheckpointPolicy parse_checkpoint_every(const std::string& text) {
  hopperdem::CheckpointPolicy policy;
  if (text.empty()) return policy;
  if (text == "off" || text == "0") return {0, 0};
  std::smatch match;
  if (!std::regex_match(text, match, std::regex(R"(([0-9]*\.?[0-9]+([eE][-+]?[0-9]+)?)\s*(s|m|h)?)")))
    throw hopperdem::InputError(fmt::format("--checkpoint-every '{}': give a simulated time (5, 0.5) or a wall-clock "
                                            "time (30s, 10m, 2h), or off",
                                            text));
  const double value = std::stod(match[1]);
  if (!match[3].matched) return {value, 0};
  const double unit = match[3] == "s" ? 1 : match[3] == "m" ? 60 : 3600;
  return {0, value * unit};
}

// The options of a command that runs a scenario as several child runs (sweep, study clogging).
void add_child_run_options(CLI::App* command, std::vector<std::string>& overrides, std::string& out,
                           hopperdem::app::ChildRunOptions& runs) {
  command->add_option("--set", overrides, "override a setting for every run: key.path=value (repeatable)");
  command->add_option("--out,-o", out, "output folder")->capture_default_str();
  command->add_option("--jobs,-j", runs.jobs, "runs side by side")->check(CLI::PositiveNumber);
  command->add_flag("--reuse", runs.reuse, "keep finished runs already in the output folder and resume interrupted ones");
  command->add_flag("--no-plot", [&runs](std::int64_t) { runs.plots = false; }, "skip each run's pictures");
}

}  // namespace

int main(int argc, char** argv) {
  // Under mpirun every rank runs this; rank 0 alone prints and writes.
  hopperdem::MpiSession mpi(argc, argv);
  const hopperdem::Communicator& comm = hopperdem::Communicator::world();
  if (comm.rank() != 0) std::cout.setstate(std::ios::failbit);
  CLI::App app{"hopperdem: discrete element simulation of filling and discharge of 2D and 3D hoppers"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("hopperdem ") + HOPPERDEM_VERSION);

  std::string scenario_file;
  std::string output_directory = "results";
  std::vector<std::string> overrides;

  CLI::App* run = app.add_subcommand("run", "run a scenario: fill, settle, discharge; write outputs to --out");
  run->add_option("scenario", scenario_file, "scenario file (TOML)")->required();
  run->add_option("--out,-o", output_directory, "output folder")->capture_default_str();
  run->add_option("--set", overrides, "override a setting: key.path=value (repeatable)");
  bool quiet = false, no_plot = false;
  run->add_flag("--quiet,-q", quiet, "no progress line");
  run->add_flag("--no-plot", no_plot, "skip the pictures (hopperdem plot makes them later)");
  std::string checkpoint_every;
  const std::string checkpoint_help =
      "write RUN_DIR/checkpoint.bin every simulated time (5) or wall-clock time (30s, 10m, 2h); off: only on "
      "SIGINT/SIGTERM (default 10m)";
  run->add_option("--checkpoint-every", checkpoint_every, checkpoint_help);

  std::string resume_directory;
  CLI::App* resume = app.add_subcommand("resume", "go on with an interrupted run from RUN_DIR/checkpoint.bin");
  resume->add_option("run_directory", resume_directory, "the interrupted run's output folder")->required();
  resume->add_flag("--quiet,-q", quiet, "no progress line");
  resume->add_flag("--no-plot", no_plot, "skip the pictures");
  resume->add_option("--checkpoint-every", checkpoint_every, checkpoint_help);
  int resume_threads = 0;
  resume->add_option("--threads", resume_threads,
                     "threads to go on with (default: the scenario's simulation.threads); the results are the same on any")
      ->check(CLI::Range(1, 1024));

  CLI::App* check = app.add_subcommand("check", "validate a scenario and print the fully resolved settings");
  check->add_option("scenario", scenario_file, "scenario file (TOML)")->required();
  check->add_option("--set", overrides, "override a setting: key.path=value (repeatable)");

  std::string shape_out = "mesh";
  CLI::App* shape = app.add_subcommand(
      "shape", "write the scenario's walls as STL files, one per surface (a mesh container's, or a 3D hopper's as "
               "a mesh.shape = \"cone\" of mesh.segments corners)");
  shape->add_option("scenario", scenario_file, "scenario file (TOML)")->required();
  shape->add_option("--set", overrides, "override a setting: key.path=value (repeatable)");
  shape->add_option("--out,-o", shape_out, "output folder")->capture_default_str();

  app.add_subcommand("settings", "print the reference of every setting (Markdown)");

  std::string run_directory;
  CLI::App* plot = app.add_subcommand("plot", "draw the pictures of a finished run into RUN_DIR/plots/");
  plot->add_option("run_directory", run_directory, "a run's output folder")->required();

  hopperdem::app::ReproduceOptions reproduce_options;
  std::string reproduce_out = reproduce_options.output_directory.string();
  CLI::App* reproduce = app.add_subcommand("reproduce", "run the paper's experiments and write a report");
  reproduce->add_option("--figure", reproduce_options.figures, "a figure to reproduce (repeatable; default all)");
  reproduce->add_option("--out,-o", reproduce_out, "output folder")->capture_default_str();
  reproduce->add_option("--jobs,-j", reproduce_options.jobs, "runs side by side")->check(CLI::PositiveNumber);
  reproduce->add_option("--study", reproduce_options.study, "a study instead of the figures: conventions");
  reproduce->add_flag("--reuse", reproduce_options.reuse,
                     "keep finished runs already in the output folder and resume interrupted ones");
  reproduce->add_flag("--no-plot", [&](std::int64_t) { reproduce_options.plots = false; }, "skip the pictures");

  hopperdem::app::SweepOptions sweep_options;
  std::string sweep_scenario, sweep_out = sweep_options.output_directory.string();
  CLI::App* sweep = app.add_subcommand("sweep", "run a scenario over a grid of settings: sweep.csv, fits, pictures");
  sweep->add_option("scenario", sweep_scenario, "scenario file (TOML)")->required();
  sweep->add_option("--vary", sweep_options.vary,
                    "a setting and its values: KEY=start:stop:step (stop included) or KEY=a,b,c (repeatable: the grid)")
      ->required();
  add_child_run_options(sweep, sweep_options.overrides, sweep_out, sweep_options.runs);

  hopperdem::app::ClogStudyOptions clog_options;
  std::string clog_scenario, clog_out = clog_options.output_directory.string();
  CLI::App* study = app.add_subcommand("study", "a study over several runs (clogging)");
  study->require_subcommand(1);
  CLI::App* clogging = study->add_subcommand(
      "clogging", "run a scenario at several small orifices until each has clogged --clogs times: avalanche "
                  "statistics, fits of the mean size against B/d, a picture");
  clogging->add_option("scenario", clog_scenario, "scenario file (TOML)")->required();
  clogging->add_option("--orifice", clog_options.orifices, "the orifices B, in sigma: a,b,c (two or more)")->required();
  clogging->add_option("--clogs", clog_options.clogs, "clogs per orifice")->capture_default_str();
  add_child_run_options(clogging, clog_options.overrides, clog_out, clog_options.runs);

  CLI11_PARSE(app, argc, argv);

  try {
    const std::filesystem::path self = std::filesystem::canonical("/proc/self/exe");
    const std::filesystem::path project = hopperdem::app::project_directory(self);
    if (app.got_subcommand("settings")) {
      std::cout << hopperdem::io::settings_reference_markdown();
      return 0;
    }
    if (app.got_subcommand("plot")) {
      std::string message;
      if (!std::filesystem::exists(std::filesystem::path(run_directory) / "summary.json")) {
        std::cerr << "error: '" << run_directory << "' holds no finished run (no summary.json)\n";
        return kBadInput;
      }
      if (hopperdem::app::plot_run(project, run_directory, &message)) {
        std::cout << "pictures in " << (std::filesystem::path(run_directory) / "plots").string() << "/\n";
        return 0;
      }
      std::cerr << "error: " << message << '\n';
      return kOutputFailed;
    }
    if (comm.parallel() && !app.got_subcommand("run") && !app.got_subcommand("resume") && !app.got_subcommand("check"))
      throw hopperdem::InputError(fmt::format("under mpirun ({} ranks) only 'hopperdem run', 'resume' and 'check' "
                                              "are available; run the others as one process",
                                              comm.size()));
    if (app.got_subcommand("reproduce")) {
      if (reproduce_options.study.empty() && reproduce_out == "results/reproduce") reproduce_out = "results/reproduce";
      else if (reproduce_out == "results/reproduce") reproduce_out = "results/" + reproduce_options.study;
      reproduce_options.output_directory = reproduce_out;
      return hopperdem::app::reproduce(reproduce_options, self);
    }
    if (app.got_subcommand("sweep")) {
      sweep_options.scenario = sweep_scenario;
      sweep_options.output_directory = sweep_out;
      return hopperdem::app::sweep(sweep_options, self);
    }
    if (app.got_subcommand("study")) {
      clog_options.scenario = clog_scenario;
      clog_options.output_directory = clog_out;
      return hopperdem::app::clogging_study(clog_options, self);
    }
    hopperdem::RunOptions options;
    options.progress = !quiet;
    options.checkpoint = parse_checkpoint_every(checkpoint_every);
    options.progress = options.progress && comm.rank() == 0;
    options.interrupted = [] { return received_signal != 0; };
    hopperdem::io::Scenario scenario;
    if (app.got_subcommand("resume")) {
      options.output_directory = resume_directory;
      options.threads = resume_threads;
    } else {
      scenario = hopperdem::io::load_scenario(scenario_file, overrides);
      if (app.got_subcommand("shape")) {
        const hopperdem::Settings& s = scenario.settings;
        std::vector<hopperdem::MeshSurface> surfaces = s.mesh_surfaces;
        if (s.dimension == 3 && s.container == hopperdem::ContainerKind::hopper) {
          hopperdem::MeshShape cone = s.mesh_shape;
          cone.kind = hopperdem::BuiltinShape::cone;
          surfaces = hopperdem::builtin_mesh(s.hopper, cone);
        } else if (s.container != hopperdem::ContainerKind::mesh) {
          throw hopperdem::InputError(fmt::format("{}: 'hopperdem shape' writes a mesh container or a 3D hopper "
                                                  "(container.kind = \"mesh\" or \"hopper\" with "
                                                  "simulation.dimension = 3)",
                                                  scenario_file));
        }
        hopperdem::io::prepare_output_directory(shape_out);
        std::cout << "# the walls of " << scenario_file << " as meshes; in a scenario:\n[container]\nkind = \"mesh\"\n";
        for (const auto& surface : surfaces) {
          const std::filesystem::path file = std::filesystem::absolute(std::filesystem::path(shape_out) / (surface.name + ".stl"));
          hopperdem::io::write_stl(file, surface.mesh, surface.name);
          std::cout << fmt::format("\n[[mesh.surfaces]]\nname = \"{}\"\nfile = \"{}\"{}\n", surface.name, file.string(),
                                   surface.gate ? "\ngate = true" : "");
        }
        return 0;
      }
      if (app.got_subcommand("check")) {
        std::cout << "# " << scenario_file << ": valid. Resolved settings (defaults included):\n\n"
                  << hopperdem::io::resolved_as_toml(scenario)
                  << fmt::format("\n# derived: contact cut-off {:.4g} sigma_ij; time-step limit {:.4g} ({})\n"
                                 "# memory: about {} (this machine has {})\n",
                                 hopperdem::cutoff_ratio(scenario.settings.law), scenario.time_step_limit,
                                 scenario.time_step_detail, scenario.memory.describe(),
                                 hopperdem::format_bytes(hopperdem::machine_memory()));
        return 0;
      }
      options.output_directory = output_directory;
      options.overrides = overrides;
    }
    install_stop_signals();
    const auto summary = app.got_subcommand("resume") ? hopperdem::resume_run(options)
                                                      : hopperdem::run_scenario(scenario, options);
    const std::string folder = options.output_directory.string();
    if (summary["status"] == "interrupted") {
      if (comm.rank() == 0)
        std::cerr << fmt::format("\ninterrupted by {} at t = {:.4f}: checkpoint and outputs so far written; go on with\n"
                               "  hopperdem resume {}\n",
                               received_signal == SIGTERM ? "SIGTERM" : "SIGINT",
                               summary["checkpoint"]["time"].get<double>(), folder);
      return 128 + (received_signal ? received_signal : SIGINT);
    }
    std::cout << hopperdem::format_report(summary)
              << fmt::format("outputs          {}/ (summary.json, timeseries.csv, discharge.csv, particles.pvd)\n",
                             folder);
    if (!no_plot && comm.rank() == 0) {
      std::string message;
      if (hopperdem::app::plot_run(project, folder, &message))
        std::cout << fmt::format("pictures         {}/plots/\n", folder);
      else
        std::cerr << "warning: " << message << '\n';
    }
    return 0;
  } catch (const hopperdem::InputError& e) {  // the same on every rank: rank 0 says it
    if (comm.rank() == 0) std::cerr << "error: " << e.what() << '\n';
    return kBadInput;
  } catch (const hopperdem::SimulationError& e) {  // every rank stops with every rank's message
    if (comm.rank() == 0) std::cerr << "\nerror: " << e.what() << '\n';
    return kRunFailed;
  } catch (const hopperdem::OutputError& e) {  // rank 0's alone: the others must not wait for it
    std::cerr << "error: " << e.what() << '\n';
    comm.abort(kOutputFailed);
    return kOutputFailed;
  }
}
