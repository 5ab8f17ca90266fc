#pragma once
// Running a scenario end to end with its outputs: run.json, timeseries.csv, discharge.csv,
// snapshots (.vtp + .pvd, optionally CSV) and summary.json, with a live progress line.
#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "hopperdem/io/checkpoint.hpp"
#include "hopperdem/session/scenario.hpp"

namespace hopperdem {

// When a run writes RUN_DIR/checkpoint.bin (besides on interruption): whichever comes first.
struct CheckpointPolicy {
  double simulated_interval = 0;  // every this much simulated time; 0: off
  double wall_seconds = 600;      // every this many wall-clock seconds; 0: off
};

struct RunOptions {
  std::filesystem::path output_directory = "results";
  std::vector<std::string> overrides;  // recorded in run.json
  bool progress = true;                // shown only when stderr is a terminal
  CheckpointPolicy checkpoint;
  // Asked after every step; true ends the run as interrupted: the checkpoint and the outputs so
  // far are written and summary.json says "interrupted" (the command line's signal handler).
  std::function<bool()> interrupted;
  // false: no files at all (a run driven from Python for its arrays and its summary alone);
  // the run still measures everything summary.json would hold.
  bool write_files = true;
  // A resumed run's threads (0: the scenario's simulation.threads); the bytes are the same on any.
  int threads = 0;
  // A resumed run's precision as asked ("double" or "mixed"; empty: the checkpoint's). Another
  // than the checkpoint's is refused: its histories and forces were made in that precision.
  std::string precision;
};

// Mean discharge rate over the quasi-steady window (SPEC §6): least-squares slope of the
// discharged mass against time, from t_open + skip until `end_fraction` of the mass inside at
// t_open has left (or the last event).
struct DischargeRate {
  bool valid = false;
  bool reached_end = false;  // the window closed at its share of the mass, not at the run's end
  double rate = 0, window_start = 0, window_end = 0;
  std::size_t events = 0;
};
DischargeRate mean_discharge_rate(const std::vector<double>& times, const std::vector<double>& masses, double open,
                                  double skip, double end_fraction, double mass_at_open);

template <int D>
class Simulation;

// A run driven from outside, a step at a time (the Python module): the command line's run cut
// at its steps. It writes what `hopperdem run` writes, in the same bytes, however it is driven.
class RunSession {
public:
  // A new run: prepares the output folder and writes run.json, the initial timeseries row and
  // snapshot, as `hopperdem run` does.
  RunSession(const io::Scenario& scenario, const RunOptions& options);
  // The run a checkpoint holds (every check that resume makes), its outputs going on in
  // options.output_directory. Throws CheckpointError.
  static RunSession restore(const io::CheckpointFile& checkpoint, const std::string& source, const RunOptions& options);
  // The run in options.output_directory from its checkpoint.bin, going on there (resume_run).
  static RunSession resume(const RunOptions& options);
  RunSession(RunSession&&) noexcept;
  RunSession& operator=(RunSession&&) noexcept;
  ~RunSession();

  int dimension() const;
  const io::Scenario& scenario() const;
  // One step and the outputs due after it; every contact of its force pass is recorded when
  // `record_all`. False once the run has ended: then finish() writes the end's outputs.
  bool advance(bool record_all = false);
  nlohmann::ordered_json finish();
  // To the end (or options.interrupted) and finish: the command line's run.
  nlohmann::ordered_json run();
  // Writes the checkpoint into the output folder and a summary that says "interrupted".
  nlohmann::ordered_json interrupt();
  // summary.json's contents as of now, "running" until the end; nothing is written.
  nlohmann::ordered_json summary() const;
  // timeseries.csv's rows so far (written or not).
  const std::string& timeseries_csv() const;
  // Dimension, time, phase and particle count.
  nlohmann::ordered_json describe() const;
  // The whole state, resumable bit for bit (restore), to `file`.
  void checkpoint(const std::filesystem::path& file);
  // The experiment and its engine; D must be dimension().
  template <int D>
  Simulation<D>& simulation();

private:
  struct State;
  explicit RunSession(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

// Throws SimulationError (blow-up) or OutputError; returns the contents of summary.json, whose
// "status" is "finished" or "interrupted".
nlohmann::ordered_json run_scenario(const io::Scenario& scenario, const RunOptions& options);

// What RUN_DIR/summary.json says of the run there: "finished", "interrupted", or "" (none).
std::string run_status(const std::filesystem::path& run_directory);

// Goes on with the run in options.output_directory from its checkpoint.bin, bit for bit as if
// it had never stopped, on any thread count (the same build: the checkpoint holds its version). Throws
// CheckpointError for a missing, damaged or incompatible checkpoint.
nlohmann::ordered_json resume_run(const RunOptions& options);

// Restores the run the bytes of a checkpoint file hold, without running it (every check that
// resume makes); returns its dimension, time, phase and particle count. The output folder is
// created but nothing is written to it.
nlohmann::ordered_json inspect_checkpoint(std::string_view bytes, const std::string& source, const RunOptions& options);

// A few lines for a person: rate, particles, phases, speed.
std::string format_report(const nlohmann::ordered_json& summary);

}  // namespace hopperdem
