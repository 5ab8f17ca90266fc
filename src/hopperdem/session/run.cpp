#include "hopperdem/session/run.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <limits>
#include <optional>
#include <nlohmann/json.hpp>
#include <set>
#include <variant>

#include "hopperdem/io/archive.hpp"
#include "hopperdem/io/atomic_file.hpp"
#include "hopperdem/io/checkpoint.hpp"
#include "hopperdem/errors.hpp"
#include "hopperdem/io/vtk.hpp"
#include "hopperdem/measure/run_measurements.hpp"
#include "hopperdem/session/checkpoint_schedule.hpp"
#include "hopperdem/session/run_files.hpp"
#include "hopperdem/session/run_summary.hpp"
#include "hopperdem/sim/simulation.hpp"

namespace hopperdem {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

namespace {

using Clock = std::chrono::steady_clock;

template <int D>
class Runner {
public:
  // A new run, or (with `state`) one restored from its checkpoint.
  Runner(const io::Scenario& scenario, const RunOptions& options, io::ArchiveReader* state = nullptr)
      : scenario_(scenario), options_(options),
        sim_(state ? Simulation<D>(scenario.settings, *state) : Simulation<D>(scenario.settings)),
        directory_(options.output_directory),
        timeseries_(directory_ / "timeseries.csv",
                    "time,phase,particles_inside,discharged_mass,kinetic_energy_translational,"
                    "kinetic_energy_rotational,contacts,largest_overlap,imbalance"),
        discharge_(directory_ / "discharge.csv", "id,time,mass,inserted,species"),
        snapshot_index_csv_(directory_ / "snapshots.csv", "index,time,phase,label,particles,contacts"),
        slices_(directory_ / "slices.csv",
                "index,time,label,height_low,height_high,particles,solid_fraction,contacts,coordination,"
                "mean_normal_load,max_normal_load"),
        pvd_(directory_ / "particles.pvd"),
        measurements_(scenario.settings, sim_.container(), sim_.engine().container_as_built(), sim_.threads()) {
    const Settings& s = scenario.settings;
    // The paper's three states (Fig. 4): filling, the static bed at t_open, discharging.
    // The "fill" snapshot halfway through the filling (count / rate for the gradual filling, not
    // half of t_open: the 3D presets' bed was at rest by then); "settle" where nothing fills.
    const bool fills = s.fill.method == FillMethod::gradual && s.fill.rate > 0;
    labels_ = {{fills ? 0.5 * std::min(s.open, s.count / s.fill.rate) : 0.5 * s.open, fills ? "fill" : "settle"},
               {s.open, "static"},
               {s.open + 0.5 * (s.dynamic_window[0] + s.dynamic_window[1]), "discharge"}};
    std::set<double> times(s.snapshot_times.begin(), s.snapshot_times.end());
    if (s.snapshot_interval > 0)
      for (double t = s.snapshot_interval; t < s.stop + 1e-9; t += s.snapshot_interval) times.insert(t);
    for (const auto& [t, label] : labels_) times.insert(t);
    for (double t : times)
      if (t > 0 && t <= s.stop + 1e-9) snapshot_times_.push_back(t);
    if (writer_) {
      if (!state) {
        io::prepare_output_directory(directory_);
        fs::remove(directory_ / "summary.json");  // a stale summary must not pass for this run's
        write_run_record(scenario, options, sim_.container().geometry);
      }
      fs::create_directories(directory_ / "snapshots");
      for (const char* folder : {"", "snapshots", "plots"}) io::remove_stale_temporaries(directory_ / folder);
      if (!state) write_walls(directory_, sim_.container(), sim_.settings());  // as built, the gate shut (a resumed run's may have slid: the file is there)
    }
    show_progress_ = writer_ && options.progress && isatty(fileno(stderr));
    next_row_ = s.timeseries_interval;
    if (state) {
      measurements_.transfer(*state);
      if (const json& carried = measurements_.carried(); carried.contains("arch")) {
        try {
          sim_.restore_arch(arch_from_summary(carried["arch"]));
        } catch (const json::exception&) {
          state->fail("the arch's carried state");
        }
      }
      transfer(*state);
      if (!state->at_end()) state->fail("data after the end of the run's state");
      resumed_at_.push_back(sim_.time());
    }
    start_ = last_progress_ = Clock::now();
    if (!state) {
      write_timeseries_row();
      snapshot();  // the initial state (empty for gradual filling)
    }
  }

  // The checkpoint's payload: the scenario it runs, then the simulation's, the measurements'
  // and the outputs' state. Streamed into the file as it is made, by rank 0; over MPI ranks every rank takes part (the
  // engine's state comes rank by rank) and the others' bytes go nowhere.
  void write_checkpoint() { write_checkpoint(directory_ / kCheckpointFile); }
  void write_checkpoint(const fs::path& path) {
    std::optional<io::CheckpointWriter> file;
    if (sim_.engine().rank() == 0) file.emplace(path, D);
    io::ArchiveWriter archive([&](std::string_view piece) {
      if (file) file->append(piece);
    });
    std::string version = HOPPERDEM_VERSION, settings = io::resolved_as_toml(scenario_),
                source = scenario_.source, base = scenario_base_directory(scenario_).string();
    int threads = sim_.threads();
    archive(version);
    archive(settings);
    archive(source);
    archive(base);
    archive(threads);
    sim_.save(archive);
    // The arch found (discharge.stop_on_arch = false goes on past it) rides in a measurement
    // block: the simulation's own state keeps its format.
    measurements_.carry(sim_.arch() ? json{{"arch", arch_summary(*sim_.arch(), scenario_.settings)}} : json::object());
    measurements_.transfer(archive);
    transfer(archive);
    archive.flush();
    if (file) file->finish();
    write_outputs();
    checkpoints_.written();
  }

  // The command line's run: step to the end, or until interrupted.
  json run() {
    while (advance()) {
      if (options_.interrupted && sim_.engine().any_rank(options_.interrupted())) return interrupt();
    }
    return finish();
  }

  // One step and the outputs due after it, with every contact of its force pass recorded when
  // `record_all` (those not needed are otherwise left out); false once the run has ended, its
  // end's outputs still to write (finish).
  bool advance(bool record_all = false) {
    const Settings& s = scenario_.settings;
    if (sim_.phase() == Phase::done) return false;
    const double next = sim_.time() + s.step;
    const bool snapshot_due =
        next_snapshot_ < snapshot_times_.size() && next + 0.5 * s.step >= snapshot_times_[next_snapshot_];
    using Recording = typename Simulation<D>::Recording;
    const bool fields_due = measurements_.wants_fields(next);
    const bool particles_due = fields_due || measurements_.wants_profile(next);
    sim_.record_contacts(record_all || snapshot_due || fields_due ? Recording::all
                         : measurements_.wants_contacts(next)    ? Recording::walls
                                                                 : Recording::none);
    sim_.step();
    if (snapshot_due || particles_due || measurements_.wants_contacts(next))
      measurements_.after_step(sim_.output_state(particles_due, true));
    if (measurements_.wants_drum_sample(sim_.time())) measurements_.sample_drum(sim_.output_state(true, false));
    const double t = sim_.time() + 0.5 * s.step;
    for (; events_written_ < sim_.discharge_events().size(); ++events_written_) {
      const auto& e = sim_.discharge_events()[events_written_];
      discharge_.row(fmt::format("{},{},{},{},{}", e.id, e.time, e.mass, e.inserted, e.species));
    }
    if (t >= next_row_) {
      write_timeseries_row();
      next_row_ += s.timeseries_interval;
    }
    while (next_snapshot_ < snapshot_times_.size() && t >= snapshot_times_[next_snapshot_]) {
      snapshot();
      ++next_snapshot_;
    }
    if (sim_.phase() == Phase::done) return false;  // the end's outputs follow; nothing left to resume
    if (sim_.engine().any_rank(checkpoint_due(t))) write_checkpoint();  // wall-clock time differs between ranks
    if (show_progress_ &&
        std::chrono::duration<double>(Clock::now() - last_progress_).count() >= s.progress_interval) {
      print_progress();
      last_progress_ = Clock::now();
    }
    return true;
  }

  // Stops where the run stands, resumable: the checkpoint in the output folder, the outputs so
  // far and a summary that says "interrupted".
  json interrupt() {
    write_checkpoint();
    if (show_progress_) std::fputs("\n", stderr);
    return write_summary("interrupted");
  }

  // The end's outputs, once advance has said the run is over.
  json finish() {
    if (show_progress_) std::fputs("\n", stderr);
    if (last_row_time_ < sim_.time()) write_timeseries_row();  // the final row, unless the last step wrote it
    if (last_snapshot_time_ < sim_.time()) snapshot();  // the final state, unless just written
    write_outputs();
    std::error_code ignored;  // a finished run has nothing to resume
    if (writer_) fs::remove(directory_ / kCheckpointFile, ignored);
    return write_summary("finished");
  }

  // The summary as summary.json would have it now, without writing it ("running" until the end).
  json summary() const { return summary_as(sim_.phase() == Phase::done ? "finished" : "running"); }

  const std::string& timeseries_csv() const { return timeseries_.text(); }
  const Simulation<D>& simulation() const { return sim_; }
  Simulation<D>& simulation() { return sim_; }

  // Where a restored run stands.
  json describe() const {
    return {{"dimension", D},
            {"time", sim_.time()},
            {"phase", phase_name(sim_.phase())},
            {"particles", sim_.particles().size()}};
  }

private:
  // The runner's own state, after the simulation's and the measurements'.
  template <class Archive>
  void transfer(Archive& archive) {
    timeseries_.transfer(archive);
    discharge_.transfer(archive);
    snapshot_index_csv_.transfer(archive);
    slices_.transfer(archive);
    pvd_.transfer(archive);
    archive(next_row_);
    archive(next_snapshot_);
    archive(events_written_);
    archive(snapshot_index_);
    archive(last_snapshot_time_);
    double wall_seconds = Archive::loading ? 0.0 : elapsed();  // saved: the wall time so far; loaded: that of the sessions before
    archive(wall_seconds);
    if constexpr (Archive::loading) elapsed_before_ = wall_seconds;
    archive(resumed_at_);
    if constexpr (Archive::loading)
      if (next_snapshot_ > snapshot_times_.size() || events_written_ > sim_.discharge_events().size())
        archive.fail("output counters beyond the run's outputs");
  }

  bool checkpoint_due(double t) {
    return options_.write_files && checkpoints_.due(t);  // without files: no folder to write it to
  }

  // Every output so far, each file whole and atomically replaced.
  void write_outputs() {
    if (!writer_) return;
    write_run_log(nullptr);
    for (const CsvTable* table : {&timeseries_, &discharge_, &snapshot_index_csv_, &slices_}) table->write();
    io::write_file_atomically(directory_ / "wall_stress.csv", measurements_.wall_stress_csv());
    for (const auto& [window, image] : measurements_.field_images()) write_fields(directory_ / ("fields_" + window + ".vti"), image);
  }

  void write_timeseries_row() {
    last_row_time_ = sim_.time();
    const auto c = sim_.engine().global_counters();
    timeseries_.row(fmt::format("{:.6g},{},{},{:.8g},{:.8g},{:.8g},{},{:.6g},{:.4g}", sim_.time(),
                                phase_name(sim_.phase()), sim_.particles_inside(), sim_.discharged_mass(),
                                sim_.translational_kinetic_energy(), sim_.rotational_kinetic_energy(), c.contacts,
                                c.largest_overlap, sim_.engine().balance().imbalance));
  }

  void snapshot() {
    const OutputState<D> state = sim_.output_state(true, true);
    const Particles<D>& p = state.particles();
    io::SnapshotView view = view_of(p, p.size(), sim_.container().periodic.any());
    ContactLoads loads;
    if (!state.contact_records().empty()) {  // a snapshot step records them all
      loads = contact_loads(p, p.size(), state.contact_records());
      view.coordination = loads.coordination;
      view.contact_normal_force = loads.normal_force;
    }
    const int index = snapshot_index_++;
    last_snapshot_time_ = sim_.time();
    const std::string name = fmt::format("snapshot_{:05}", index);
    const std::string label = label_at(sim_.time());
    if (sim_.engine().ranks() > 1) {
      // VTK in pieces: each rank writes its own particles, rank 0 the .pvtp that lists them.
      const std::string piece = fmt::format("{}_{}.vtp", name, sim_.engine().rank());
      if (options_.write_files)
        io::write_vtp(directory_ / "snapshots" / piece, view_of(sim_.particles(), sim_.engine().owned(), sim_.container().periodic.any()));
      std::vector<std::string> pieces;
      for (int r = 0; r < sim_.engine().ranks(); ++r) pieces.push_back(fmt::format("{}_{}.vtp", name, r));
      if (writer_) io::write_pvtp(directory_ / "snapshots" / (name + ".pvtp"), pieces);
      pvd_.add(sim_.time(), "snapshots/" + name + ".pvtp", writer_);
    } else {
      if (writer_) io::write_vtp(directory_ / "snapshots" / (name + ".vtp"), view);
      pvd_.add(sim_.time(), "snapshots/" + name + ".vtp", writer_);
    }
    std::string csv, contacts;
    if (scenario_.settings.snapshot_csv) {
      csv = "snapshots/" + name + ".csv";
      if (writer_) io::write_snapshot_csv(directory_ / csv, view);
      if (scenario_.settings.contact_csv && sim_.engine().any_rank(!state.contact_records().empty())) {
        contacts = fmt::format("snapshots/contacts_{:05}.csv", index);
        if (writer_) io::write_file_atomically(directory_ / contacts, contacts_csv(state.contact_records()));
      }
    }
    snapshot_index_csv_.row(
        fmt::format("{},{:.6g},{},{},{},{}", index, sim_.time(), phase_name(sim_.phase()), label, csv, contacts));
    for (const Slice& slice :
         horizontal_slices(p, state.contact_records(), sim_.container(), scenario_.settings.slice_thickness))
      slices_.row(fmt::format("{},{:.6g},{},{:.6g},{:.6g},{},{:.6g},{},{:.6g},{:.6g},{:.6g}", index, sim_.time(),
                              label, slice.height_low, slice.height_high, slice.particles, slice.solid_fraction,
                              slice.contacts, slice.coordination, slice.mean_normal_load, slice.max_normal_load));
    if (label == "static") measurements_.analyse_static_bed(state);
    if (!label.empty()) measurements_.analyse_contacts(label, state);
    write_outputs();
  }

  std::string label_at(double t) const {
    for (const auto& [time, label] : labels_)
      if (std::abs(t - time) < 0.5 * scenario_.settings.step) return label;
    return "";
  }

  double elapsed() const { return elapsed_before_ + std::chrono::duration<double>(Clock::now() - start_).count(); }

  void print_progress() const {
    const double wall = elapsed();
    const double fraction = sim_.time() / scenario_.settings.stop;
    std::fprintf(stderr, "\r%-9s t = %8.2f / %.2f  inside %7zu  discharged %7zu  %.3g particle-steps/s  left %s   ",
                 phase_name(sim_.phase()), sim_.time(), scenario_.settings.stop, sim_.particles_inside(),
                 sim_.discharge_events().size(), sim_.particle_steps() / std::max(wall, 1e-9),
                 format_duration(wall * (1 - fraction) / std::max(fraction, 1e-9)).c_str());
    std::fflush(stderr);
  }

  json write_summary(const std::string& status) const {
    const json summary = summary_as(status);
    if (!writer_) return summary;
    if (scenario_.settings.clogging.enabled) {
      std::string csv = "flow_stopped,detected,avalanche,moved\n";
      for (const ClogEvent& c : sim_.clogs())
        csv += fmt::format("{},{},{},{}\n", c.flow_stopped, c.detected, c.avalanche, c.moved);
      io::write_file_atomically(directory_ / "clogs.csv", csv);
    }
    io::write_file_atomically(directory_ / "summary.json", summary.dump(2) + "\n");
    write_run_log(&summary);
    return summary;
  }

  // run.log: what the run has said so far (the scenario's warnings, the simulation's notes), and
  // its report once it has one; rewritten with the outputs, so that a crash leaves it to the last.
  void write_run_log(const json* summary) const {
    std::string text = fmt::format("hopperdem {} run of {} into {}\n", HOPPERDEM_VERSION, scenario_.source,
                                   directory_.string());
    for (const std::string& warning : scenario_.warnings) text += "warning: " + warning + "\n";
    for (const std::string& line : sim_.log()) text += line + "\n";
    if (summary && (*summary)["status"] == "finished") text += "\n" + format_report(*summary);
    else if (summary) text += fmt::format("\ninterrupted at t = {:.4f}: hopperdem resume {}\n", sim_.time(), directory_.string());
    io::write_file_atomically(directory_ / "run.log", text);
  }

  json summary_as(const std::string& status) const {
    return run_summary(scenario_.settings, sim_, measurements_, {status, directory_, resumed_at_, elapsed(), scenario_.warnings});
  }

  const io::Scenario& scenario_;
  const RunOptions& options_;
  Simulation<D> sim_;
  // Over MPI ranks every rank runs the same loop; rank 0 writes the files.
  const bool writer_ = sim_.engine().rank() == 0 && options_.write_files;
  fs::path directory_;
  CsvTable timeseries_, discharge_, snapshot_index_csv_, slices_;
  io::PvdIndex pvd_;
  RunMeasurements<D> measurements_;
  std::vector<std::pair<double, std::string>> labels_;
  std::vector<double> snapshot_times_;
  // where the outputs stand (saved in checkpoints)
  double next_row_ = 0;
  double last_row_time_ = -std::numeric_limits<double>::infinity();  // of this session's last row (a resumed run's last step writes its own)
  std::size_t next_snapshot_ = 0, events_written_ = 0;
  int snapshot_index_ = 0;
  double last_snapshot_time_ = -1.0;
  double elapsed_before_ = 0;        // wall-clock seconds of the sessions before this one
  std::vector<double> resumed_at_;   // simulated times this run was resumed at
  bool show_progress_ = false;
  CheckpointSchedule checkpoints_{options_.checkpoint, sim_.time()};  // sim_ (above) is restored by then
  Clock::time_point start_, last_progress_;
};

}  // namespace

struct RunSession::State {
  // The runner refers to the scenario and the options: they live here, beside it.
  io::Scenario scenario;
  RunOptions options;
  std::variant<std::unique_ptr<Runner<2>>, std::unique_ptr<Runner<3>>> runner;

  template <class F>
  decltype(auto) visit(F&& f) const {
    return std::visit([&](const auto& r) -> decltype(auto) { return f(*r); }, runner);
  }
  template <class F>
  decltype(auto) visit(F&& f) {
    return std::visit([&](auto& r) -> decltype(auto) { return f(*r); }, runner);
  }
  void start(io::ArchiveReader* saved) {
    if (scenario.settings.dimension == 2) runner = std::make_unique<Runner<2>>(scenario, options, saved);
    else runner = std::make_unique<Runner<3>>(scenario, options, saved);
  }
};

RunSession::RunSession(std::unique_ptr<State> state) : state_(std::move(state)) {}
RunSession::RunSession(RunSession&&) noexcept = default;
RunSession& RunSession::operator=(RunSession&&) noexcept = default;
RunSession::~RunSession() = default;

RunSession::RunSession(const io::Scenario& scenario, const RunOptions& options)
    : state_(std::make_unique<State>(State{scenario, options, {}})) {
  state_->start(nullptr);
}

RunSession RunSession::restore(const io::CheckpointFile& checkpoint, const std::string& source,
                               const RunOptions& options) {
  io::ArchiveReader saved(checkpoint.payload(), source);
  std::string version, settings, scenario_source, base;
  int threads = 0;
  saved(version);
  if (version == io::kEngineCheckpointMark)
    throw CheckpointError(fmt::format("'{}' is a checkpoint of Python's hopperdem.Engine, not of a run: load it with "
                                      "hopperdem.Engine.load('{}')",
                                      source, source));
  saved(settings);
  saved(scenario_source);
  saved(base);
  saved(threads);
  if (version != HOPPERDEM_VERSION)
    throw CheckpointError(fmt::format("checkpoint '{}' was written by hopperdem {}; this is {}, whose results could "
                                      "differ: resume it with hopperdem {}",
                                      source, version, HOPPERDEM_VERSION, version));
  auto state = std::make_unique<State>(State{
      io::parse_scenario(settings, scenario_source + " (as saved in " + source + ")", {}, base), options, {}});
  if (state->scenario.settings.dimension != checkpoint.dimension) saved.fail("a scenario of another dimension");
  // The thread count it ran on is recorded; it changes no sum (the forces are added in list
  // order on any), so the run goes on with the scenario's or the one asked for.
  if (threads < 1 || threads > 1024) saved.fail("a thread count outside 1 to 1024");
  const std::string precision = state->scenario.settings.precision == Precision::mixed ? "mixed" : "double";
  if (!options.precision.empty() && options.precision != precision)
    throw CheckpointError(fmt::format("checkpoint '{}' is of a run in {} precision: it goes on only in {} (asked: {}); "
                                      "to go on in {}, start a run from its last snapshot (fill.method = \"file\") "
                                      "with simulation.precision = \"{}\"",
                                      source, precision, precision, options.precision, options.precision,
                                      options.precision));
  if (options.threads > 0) state->scenario.settings.threads = options.threads;
  state->start(&saved);
  return RunSession(std::move(state));
}

int RunSession::dimension() const { return state_->scenario.settings.dimension; }
const io::Scenario& RunSession::scenario() const { return state_->scenario; }
bool RunSession::advance(bool record_all) {
  return state_->visit([&](auto& r) { return r.advance(record_all); });
}
json RunSession::run() {
  return state_->visit([](auto& r) { return r.run(); });
}
json RunSession::finish() {
  return state_->visit([](auto& r) { return r.finish(); });
}
json RunSession::interrupt() {
  return state_->visit([](auto& r) { return r.interrupt(); });
}
json RunSession::summary() const {
  return state_->visit([](const auto& r) { return r.summary(); });
}
json RunSession::describe() const {
  return state_->visit([](const auto& r) { return r.describe(); });
}
const std::string& RunSession::timeseries_csv() const {
  return state_->visit([](const auto& r) -> const std::string& { return r.timeseries_csv(); });
}
void RunSession::checkpoint(const fs::path& file) {
  state_->visit([&](auto& r) { r.write_checkpoint(file); });
}
template <int D>
Simulation<D>& RunSession::simulation() {
  return std::get<std::unique_ptr<Runner<D>>>(state_->runner)->simulation();
}
template Simulation<2>& RunSession::simulation<2>();
template Simulation<3>& RunSession::simulation<3>();

json run_scenario(const io::Scenario& scenario, const RunOptions& options) {
  return RunSession(scenario, options).run();
}

std::string run_status(const fs::path& run_directory) {
  std::ifstream in(run_directory / "summary.json");
  const json summary = json::parse(in, nullptr, false);
  return summary.is_object() && summary.contains("status") && summary["status"].is_string()
             ? summary["status"].get<std::string>()
             : "";
}

RunSession RunSession::resume(const RunOptions& options) {
  const fs::path file = options.output_directory / kCheckpointFile;
  if (!fs::exists(file)) {
    const std::string status = run_status(options.output_directory);
    throw CheckpointError(fmt::format("'{}' has no {}: {}", options.output_directory.string(), kCheckpointFile,
                                      status == "finished"      ? "the run there has finished"
                                      : status == "interrupted" ? "the interrupted run's checkpoint has been removed"
                                                                : "it holds no resumable run"));
  }
  RunSession session = RunSession::restore(io::read_checkpoint(file), file.string(), options);
  fs::remove(options.output_directory / "summary.json");  // the run is live again
  return session;
}

json resume_run(const RunOptions& options) { return RunSession::resume(options).run(); }

json inspect_checkpoint(std::string_view bytes, const std::string& source, const RunOptions& options) {
  return RunSession::restore(io::decode_checkpoint(std::string(bytes), source), source, options).describe();
}

}  // namespace hopperdem
