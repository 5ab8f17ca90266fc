#include "hopperdem/io/vtk.hpp"

#include <bit>
#include <iterator>
#include <stdexcept>
#include <string_view>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "hopperdem/io/atomic_file.hpp"
#include "hopperdem/io/base64.hpp"
#include "hopperdem/io/particle_csv.hpp"

namespace hopperdem::io {
namespace {

// Every array written here has 8-byte values (UInt64, Int64, Float64), so each is collected as
// 64-bit patterns and serialised byte by byte: little-endian as declared, whatever the host.
using Words = std::vector<std::uint64_t>;

void append_little_endian(std::string& bytes, std::uint64_t word) {
  for (int shift = 0; shift < 64; shift += 8) bytes += static_cast<char>(word >> shift & 0xff);
}

// One inline binary DataArray: base64 of the UInt64 byte count followed by the data.
void append_data_array(std::string& xml, std::string_view type, std::string_view name,
                       int components, const Words& words) {
  std::string bytes;
  bytes.reserve(8 * (words.size() + 1));
  append_little_endian(bytes, 8 * words.size());
  for (const std::uint64_t word : words) append_little_endian(bytes, word);
  fmt::format_to(std::back_inserter(xml),
                 "        <DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\" "
                 "format=\"binary\">{}</DataArray>\n",
                 type, name, components, base64_encode(bytes));
}

std::size_t spin_components(int dimension) { return dimension == 2 ? 1 : 3; }

void check_view(const SnapshotView& snapshot) {
  if (snapshot.dimension != 2 && snapshot.dimension != 3) {
    throw std::invalid_argument(
        fmt::format("SnapshotView: dimension {} is not 2 or 3", snapshot.dimension));
  }
  const std::size_t count = snapshot.count;
  const std::size_t dimension = static_cast<std::size_t>(snapshot.dimension);
  if (snapshot.id.size() != count || snapshot.diameter.size() != count || snapshot.species.size() != count ||
      snapshot.position.size() != count * dimension ||
      snapshot.velocity.size() != count * dimension ||
      snapshot.angular_velocity.size() != count * spin_components(snapshot.dimension) ||
      (!snapshot.fixed.empty() && snapshot.fixed.size() != count) ||
      (!snapshot.image.empty() && snapshot.image.size() != 2 * count) ||
      snapshot.coordination.size() != snapshot.contact_normal_force.size() ||
      (!snapshot.coordination.empty() && snapshot.coordination.size() != count)) {
    throw std::invalid_argument("SnapshotView: array sizes do not match count and dimension");
  }
}

// Pads 2D vectors with z = 0, since VTK points and vectors always have three components.
Words vectors_3d(std::span<const double> packed, std::size_t count, std::size_t dimension) {
  Words words;
  words.reserve(3 * count);
  for (std::size_t particle = 0; particle < count; ++particle) {
    for (std::size_t axis = 0; axis < 3; ++axis) {
      words.push_back(std::bit_cast<std::uint64_t>(
          axis < dimension ? packed[particle * dimension + axis] : 0.0));
    }
  }
  return words;
}

Words doubles(std::span<const double> values, double scale) {
  Words words;
  words.reserve(values.size());
  for (const double value : values) words.push_back(std::bit_cast<std::uint64_t>(value * scale));
  return words;
}

std::string xml_escape(std::string_view text) {
  std::string escaped;
  for (const char character : text) {
    switch (character) {
      case '&': escaped += "&amp;"; break;
      case '<': escaped += "&lt;"; break;
      case '>': escaped += "&gt;"; break;
      case '"': escaped += "&quot;"; break;
      default: escaped += character;
    }
  }
  return escaped;
}

// The opening of a PolyData file, up to its piece's first child.
std::string polydata_opening(std::size_t points, std::size_t verts, std::size_t lines, std::size_t polys) {
  return fmt::format(
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
      "  <PolyData>\n"
      "    <Piece NumberOfPoints=\"{}\" NumberOfVerts=\"{}\" NumberOfLines=\"{}\" NumberOfStrips=\"0\" "
      "NumberOfPolys=\"{}\">\n",
      points, verts, lines, polys);
}

// Cells of `per_cell` corners each (Lines: 2, Polys: 3) with each cell's surface number.
void write_cells_vtp(const std::filesystem::path& path, std::span<const double> points,
                     std::span<const std::uint64_t> corners, std::span<const std::uint64_t> surface,
                     std::size_t per_cell) {
  const std::size_t cells = surface.size();
  const bool lines = per_cell == 2;
  Words offsets(cells);
  for (std::size_t t = 0; t < cells; ++t) offsets[t] = per_cell * (t + 1);
  std::string xml = polydata_opening(points.size() / 3, 0, lines ? cells : 0, lines ? 0 : cells) + "      <CellData>\n";
  append_data_array(xml, "UInt64", "surface", 1, Words(surface.begin(), surface.end()));
  xml += "      </CellData>\n      <Points>\n";
  append_data_array(xml, "Float64", "Points", 3, doubles(points, 1.0));
  xml += lines ? "      </Points>\n      <Lines>\n" : "      </Points>\n      <Polys>\n";
  append_data_array(xml, "Int64", "connectivity", 1, Words(corners.begin(), corners.end()));
  append_data_array(xml, "Int64", "offsets", 1, offsets);
  xml += lines ? "      </Lines>\n" : "      </Polys>\n";
  xml += "    </Piece>\n  </PolyData>\n</VTKFile>\n";
  write_file_atomically(path, xml);
}

}  // namespace

void write_vtp(const std::filesystem::path& path, const SnapshotView& snapshot) {
  check_view(snapshot);
  const std::size_t count = snapshot.count;
  const std::size_t dimension = static_cast<std::size_t>(snapshot.dimension);

  Words angular_velocity;
  if (snapshot.dimension == 2) {
    // A 2D spin is about z, so it becomes (0, 0, omega) for ParaView.
    angular_velocity.reserve(3 * count);
    for (const double omega : snapshot.angular_velocity) {
      angular_velocity.insert(angular_velocity.end(), {0, 0, std::bit_cast<std::uint64_t>(omega)});
    }
  } else {
    angular_velocity = doubles(snapshot.angular_velocity, 1.0);
  }
  // One vertex cell per point: without cells ParaView loads the points but draws nothing.
  Words connectivity(count);
  Words offsets(count);
  for (std::size_t particle = 0; particle < count; ++particle) {
    connectivity[particle] = particle;
    offsets[particle] = particle + 1;
  }

  std::string xml = polydata_opening(count, count, 0, 0) + "      <PointData>\n";
  append_data_array(xml, "UInt64", "id", 1, Words(snapshot.id.begin(), snapshot.id.end()));
  append_data_array(xml, "Int64", "species", 1, Words(snapshot.species.begin(), snapshot.species.end()));
  append_data_array(xml, "Float64", "diameter", 1, doubles(snapshot.diameter, 1.0));
  // The radius is redundant but lets the Glyph filter scale spheres without a Calculator.
  append_data_array(xml, "Float64", "radius", 1, doubles(snapshot.diameter, 0.5));
  append_data_array(xml, "Float64", "velocity", 3, vectors_3d(snapshot.velocity, count, dimension));
  append_data_array(xml, "Float64", "angular_velocity", 3, angular_velocity);
  if (!snapshot.coordination.empty()) {
    append_data_array(xml, "Int64", "coordination", 1,
                      Words(snapshot.coordination.begin(), snapshot.coordination.end()));
    append_data_array(xml, "Float64", "contact_normal_force", 1, doubles(snapshot.contact_normal_force, 1.0));
  }
  xml += "      </PointData>\n      <Points>\n";
  append_data_array(xml, "Float64", "Points", 3, vectors_3d(snapshot.position, count, dimension));
  xml += "      </Points>\n      <Verts>\n";
  append_data_array(xml, "Int64", "connectivity", 1, connectivity);
  append_data_array(xml, "Int64", "offsets", 1, offsets);
  xml += "      </Verts>\n    </Piece>\n  </PolyData>\n</VTKFile>\n";
  write_file_atomically(path, xml);
}

void write_triangles_vtp(const std::filesystem::path& path, std::span<const double> points,
                         std::span<const std::uint64_t> corners, std::span<const std::uint64_t> surface) {
  write_cells_vtp(path, points, corners, surface, 3);
}

void write_lines_vtp(const std::filesystem::path& path, std::span<const double> points,
                     std::span<const std::uint64_t> corners, std::span<const std::uint64_t> surface) {
  write_cells_vtp(path, points, corners, surface, 2);
}

void write_vti(const std::filesystem::path& path, const std::array<int, 3>& points,
               const std::array<double, 3>& origin, const std::array<double, 3>& spacing,
               const std::vector<ImageArray>& arrays) {
  const std::size_t count = static_cast<std::size_t>(points[0]) * points[1] * points[2];
  const std::string extent = fmt::format("0 {} 0 {} 0 {}", points[0] - 1, points[1] - 1, points[2] - 1);
  std::string xml = fmt::format(
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
      "  <ImageData WholeExtent=\"{0}\" Origin=\"{1} {2} {3}\" Spacing=\"{4} {5} {6}\">\n"
      "    <Piece Extent=\"{0}\">\n      <PointData>\n",
      extent, origin[0], origin[1], origin[2], spacing[0], spacing[1], spacing[2]);
  for (const ImageArray& a : arrays) {
    if (a.values.size() != count * static_cast<std::size_t>(a.components))
      throw std::invalid_argument(fmt::format("write_vti: array {} has {} values, not {} x {}", a.name,
                                              a.values.size(), count, a.components));
    append_data_array(xml, "Float64", a.name, a.components, doubles(a.values, 1.0));
  }
  xml += "      </PointData>\n    </Piece>\n  </ImageData>\n</VTKFile>\n";
  write_file_atomically(path, xml);
}

void write_pvtp(const std::filesystem::path& path, const std::vector<std::string>& pieces) {
  // The arrays of write_vtp, declared once for every piece.
  std::string xml =
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"PPolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
      "  <PPolyData GhostLevel=\"0\">\n"
      "    <PPointData>\n"
      "      <PDataArray type=\"UInt64\" Name=\"id\" NumberOfComponents=\"1\"/>\n"
      "      <PDataArray type=\"Int64\" Name=\"species\" NumberOfComponents=\"1\"/>\n"
      "      <PDataArray type=\"Float64\" Name=\"diameter\" NumberOfComponents=\"1\"/>\n"
      "      <PDataArray type=\"Float64\" Name=\"radius\" NumberOfComponents=\"1\"/>\n"
      "      <PDataArray type=\"Float64\" Name=\"velocity\" NumberOfComponents=\"3\"/>\n"
      "      <PDataArray type=\"Float64\" Name=\"angular_velocity\" NumberOfComponents=\"3\"/>\n"
      "    </PPointData>\n"
      "    <PPoints>\n"
      "      <PDataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\"/>\n"
      "    </PPoints>\n";
  for (const std::string& piece : pieces) fmt::format_to(std::back_inserter(xml), "    <Piece Source=\"{}\"/>\n", piece);
  xml += "  </PPolyData>\n</VTKFile>\n";
  write_file_atomically(path, xml);
}

void write_snapshot_csv(const std::filesystem::path& path, const SnapshotView& snapshot) {
  check_view(snapshot);
  // "{}" prints the shortest text that parses back to the same double, so a snapshot can be
  // used as the initial particle file of another run without drift.
  std::string csv;
  const auto out = std::back_inserter(csv);
  const bool three = snapshot.dimension == 3;
  csv += particle_csv_header(snapshot.dimension, !snapshot.fixed.empty(), !snapshot.image.empty()) + "\n";
  for (std::size_t particle = 0; particle < snapshot.count; ++particle) {
    const auto position = snapshot.position.subspan(snapshot.dimension * particle, snapshot.dimension);
    const auto velocity = snapshot.velocity.subspan(snapshot.dimension * particle, snapshot.dimension);
    const auto spin = snapshot.angular_velocity.subspan(spin_components(snapshot.dimension) * particle,
                                                        spin_components(snapshot.dimension));
    fmt::format_to(out, "{},{},{},{},{},{}", snapshot.id[particle], fmt::join(position, ","),
                   fmt::join(velocity, ","), fmt::join(spin, ","), snapshot.diameter[particle],
                   snapshot.species[particle]);
    if (!snapshot.fixed.empty()) fmt::format_to(out, ",{}", snapshot.fixed[particle] ? 1 : 0);
    if (!snapshot.image.empty()) {
      fmt::format_to(out, ",{}", snapshot.image[2 * particle]);
      if (three) fmt::format_to(out, ",{}", snapshot.image[2 * particle + 1]);
    }
    csv += '\n';
  }
  write_file_atomically(path, csv);
}

void PvdIndex::add(double time, const std::string& relative_file, bool write) {
  entries_.emplace_back(time, relative_file);
  if (!write) return;
  std::string xml =
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n"
      "  <Collection>\n";
  for (const auto& [entry_time, file] : entries_) {
    fmt::format_to(std::back_inserter(xml),
                   "    <DataSet timestep=\"{}\" group=\"\" part=\"0\" file=\"{}\"/>\n", entry_time,
                   xml_escape(file));
  }
  xml += "  </Collection>\n</VTKFile>\n";
  write_file_atomically(path_, xml);
}

}  // namespace hopperdem::io
