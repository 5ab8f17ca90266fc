#pragma once
// The run's output files, as the runner (run.cpp) writes them: its CSV tables, run.json, the
// walls, the snapshots' particle views and contact lists, the fields as VTK images.
#include <cstddef>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "hopperdem/geometry/container.hpp"
#include "hopperdem/io/atomic_file.hpp"
#include "hopperdem/io/vtk.hpp"
#include "hopperdem/measure/field_map.hpp"
#include "hopperdem/session/run.hpp"
#include "hopperdem/session/scenario.hpp"
#include "hopperdem/sim/engine.hpp"

namespace hopperdem {

inline constexpr const char* kCheckpointFile = "checkpoint.bin";

// A CSV output kept in memory and written whole, atomically: at each snapshot, checkpoint,
// interruption and at the end. The file on disk is always complete up to one of those moments,
// and the checkpoint holds the same rows, so a resumed run goes on with exactly them.
class CsvTable {
 public:
  CsvTable(std::filesystem::path path, const std::string& header) : path_(std::move(path)), text_(header + '\n') {}
  void row(const std::string& line) {
    text_ += line;
    text_ += '\n';
  }
  void write() const { io::write_file_atomically(path_, text_); }
  const std::string& text() const { return text_; }
  template <class Archive>
  void transfer(Archive& archive) {
    archive(text_);
  }
 private:
  std::filesystem::path path_;
  std::string text_;
};

std::string format_duration(double seconds);  // "3.2 years", "4.1 days", "1h05m", "3m20s", "42s"; "?" if unknown
// The folder a scenario's relative paths (particles.file) are taken from.
std::filesystem::path scenario_base_directory(const io::Scenario& scenario);
// run.json: what ran, with which settings, built how, in which container.
void write_run_record(const io::Scenario& scenario, const RunOptions& options, const ContainerGeometry& container);
// The container's walls (walls.vtp, beside particles.pvd in ParaView), coloured by surface.
template <int D>
void write_walls(const std::filesystem::path& directory, const Container<D>& container, const Settings& s);
// A window's fields as VTK image data.
void write_fields(const std::filesystem::path& path, const FieldImage& image);
// The first `count` particles as a snapshot writer sees them (the image counters: periodic).
template <int D>
io::SnapshotView view_of(const Particles<D>& p, std::size_t count, bool periodic);
// The contacts of the last force pass as CSV: point, F_N, |F_t|, δ_t and δ_t/δ_max (Figs 10, 15).
template <int D>
std::string contacts_csv(const std::vector<ContactRecord<D>>& records);

// Each of the first `count` particles' contacts and the sum of their normal forces F_N, from a
// step's contact records (a pair's counts for both; a wall's for its particle): the snapshot's
// coordination and contact_normal_force, to colour by.
struct ContactLoads {
  std::vector<std::int32_t> coordination;
  std::vector<double> normal_force;
};
template <int D>
ContactLoads contact_loads(const Particles<D>& p, std::size_t count, const std::vector<ContactRecord<D>>& records);

}  // namespace hopperdem
