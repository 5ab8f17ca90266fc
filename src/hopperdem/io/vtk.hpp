#pragma once
// Particle snapshots as VTK XML PolyData (.vtp, binary, base64-inlined) and a .pvd index
// that ParaView opens as a time series. Also a plain CSV snapshot.
#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace hopperdem::io {

// A read-only view of the particle arrays. Vectors are packed per particle:
// position/velocity have count*dimension doubles; angular_velocity has count*1 (2D) or
// count*3 (3D) doubles. 2D points are written with z = 0.
struct SnapshotView {
  int dimension = 3;
  std::size_t count = 0;
  std::span<const std::uint64_t> id;
  std::span<const double> position;
  std::span<const double> velocity;
  std::span<const double> angular_velocity;
  std::span<const double> diameter;
  std::span<const std::int32_t> species;  // a mixture's component (count values)
  // Written only when given: whether each particle is fixed (a chute's base), and the periods
  // each has crossed (a periodic container: two per particle, x then y).
  std::span<const char> fixed = {};
  std::span<const std::int32_t> image = {};
  // Written to the .vtp when given, for ParaView to colour by: each particle's contacts (walls
  // included) and the sum of their normal forces F_N.
  std::span<const std::int32_t> coordination = {};
  std::span<const double> contact_normal_force = {};
};

void write_vtp(const std::filesystem::path& path, const SnapshotView& snapshot);
// The index of a snapshot written in pieces (one .vtp per MPI rank, paths relative to the
// .pvtp's folder): ParaView opens it as one data set.
void write_pvtp(const std::filesystem::path& path, const std::vector<std::string>& pieces);
void write_snapshot_csv(const std::filesystem::path& path, const SnapshotView& snapshot);
// Wall triangles as PolyData: `points` packed x, y, z; `corners` three point indices per
// triangle; `surface` each triangle's surface number (cell data, to colour them by).
void write_triangles_vtp(const std::filesystem::path& path, std::span<const double> points,
                         std::span<const std::uint64_t> corners, std::span<const std::uint64_t> surface);
// Wall segments (2D walls, in the x–y plane) as PolyData lines: `corners` two per segment.
void write_lines_vtp(const std::filesystem::path& path, std::span<const double> points,
                     std::span<const std::uint64_t> corners, std::span<const std::uint64_t> surface);

// A map of fields as VTK ImageData (.vti, point data): points[0] × points[1] × points[2] points
// at origin + index × spacing, x fastest; each array `components` values per point.
struct ImageArray {
  std::string name;
  int components = 1;
  std::span<const double> values;
};
void write_vti(const std::filesystem::path& path, const std::array<int, 3>& points,
               const std::array<double, 3>& origin, const std::array<double, 3>& spacing,
               const std::vector<ImageArray>& arrays);

// Collects (time, file) pairs and rewrites the .pvd after each addition, so a crashed run
// still leaves an index of the snapshots it wrote.
class PvdIndex {
public:
  explicit PvdIndex(std::filesystem::path path) : path_(std::move(path)) {}
  // `write` false: the entry only (another process writes the file).
  void add(double time, const std::string& relative_file, bool write = true);
  // Saves or loads the entries (a resumed run goes on adding to them).
  template <class Archive>
  void transfer(Archive& archive) {
    std::vector<double> times;
    std::vector<std::string> files;
    for (const auto& [time, file] : entries_) {
      times.push_back(time);
      files.push_back(file);
    }
    archive(times);
    archive(files);
    if constexpr (Archive::loading) {
      if (times.size() != files.size()) archive.fail("snapshot index of different lengths");
      entries_.clear();
      for (std::size_t k = 0; k < times.size(); ++k) entries_.emplace_back(times[k], files[k]);
    }
  }
private:
  std::filesystem::path path_;
  std::vector<std::pair<double, std::string>> entries_;
};

}  // namespace hopperdem::io
