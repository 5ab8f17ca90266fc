#include "hopperdem/session/run_files.hpp"

#include <unordered_map>

#include <fmt/format.h>

#include <cmath>
#include <ctime>
#include <optional>

#include "hopperdem/io/atomic_file.hpp"
#include "hopperdem/io/vtk.hpp"

namespace hopperdem {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

namespace {

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  return buffer;
}

// run.json's "container": its measures, for the plots (scripts/plot_run.py and others).
json container_record(const ContainerGeometry& g) {
  auto number_or_null = [](const std::optional<double>& x) { return x ? json(*x) : json(nullptr); };
  json outline = json::array();
  for (const auto& [r, z] : g.outline) outline.push_back({r, z});
  return {{"kind", kContainerKindNames[static_cast<std::size_t>(g.kind)]},
          {"dimension", g.dimension},
          {"orifice_width", number_or_null(g.orifice_width)},
          {"orifice_center", g.orifice_center},
          {"transition_height", g.transition_height},
          {"virtual_apex", number_or_null(g.virtual_apex)},
          {"height", g.height},
          {"diameter", g.diameter},
          {"half_angle", g.half_angle},
          {"outline", outline}};
}

}  // namespace

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  constexpr double day = 86400, year = 365.25 * day;
  if (seconds >= year) return fmt::format("{:.3g} years", seconds / year);
  if (seconds >= 2 * day) return fmt::format("{:.3g} days", seconds / day);
  const long s = static_cast<long>(seconds + 0.5);
  if (s >= 3600) return fmt::format("{}h{:02}m", s / 3600, (s % 3600) / 60);
  if (s >= 60) return fmt::format("{}m{:02}s", s / 60, s % 60);
  return fmt::format("{}s", s);
}

// The folder a scenario's relative paths (particles.file) are taken from.
fs::path scenario_base_directory(const io::Scenario& scenario) {
  return fs::absolute(fs::path(scenario.source)).parent_path();
}

// run.json: what ran, with which settings, built how, in which container.
void write_run_record(const io::Scenario& scenario, const RunOptions& options, const ContainerGeometry& container) {
  json record;
  record["program"] = "hopperdem";
  record["version"] = HOPPERDEM_VERSION;
  record["build_type"] = HOPPERDEM_BUILD_TYPE;
  record["scenario"] = scenario.source;
  record["overrides"] = options.overrides;
  record["seed"] = scenario.settings.seed;
  record["started"] = utc_now();
  record["derived"] = {{"cutoff_ratio", cutoff_ratio(scenario.settings.law)},
                       {"time_step_limit", scenario.time_step_limit},
                       {"time_step_check", scenario.time_step_detail},
                       {"memory_estimate_bytes", scenario.memory.total()},
                       {"memory_estimate", scenario.memory.describe()}};
  record["container"] = container_record(container);
  record["settings"] = json::parse(io::resolved_as_json(scenario));
  io::write_file_atomically(options.output_directory / "run.json", record.dump(2) + "\n");
}

// The container's walls (walls.vtp, beside particles.pvd in ParaView), coloured by surface:
// in 2D its segments as lines in the x–y plane; in 3D a mesh's triangles, a hopper as the
// cone of mesh.segments corners (`hopperdem shape`'s) and a box as its faces' triangles.
template <int D>
void write_walls(const fs::path& directory, const Container<D>& container, const Settings& s) {
  std::vector<double> points;
  std::vector<std::uint64_t> corners, surface;
  auto add = [&](std::initializer_list<Vec<D>> cell, int of) {
    for (const Vec<D>& x : cell) {
      corners.push_back(points.size() / 3);
      points.insert(points.end(), {x[0], x[1], D == 3 ? x[D - 1] : 0.0});
    }
    surface.push_back(static_cast<std::uint64_t>(of));
  };
  if constexpr (D == 2) {
    for (const auto& patch : container.patches) {
      const Segment& segment = std::get<Segment>(patch.shape);
      add({segment.a, segment.b}, patch.surface);
    }
    io::write_lines_vtp(directory / "walls.vtp", points, corners, surface);
  } else {
    if (container.kind == ContainerKind::mesh) {
      for (const auto& patch : container.patches)
        if (const auto* triangle = std::get_if<Triangle>(&patch.shape)) add({triangle->a, triangle->b, triangle->c}, patch.surface);
    } else {
      const std::vector<MeshSurface> surfaces = container.kind == ContainerKind::hopper
                                                    ? hopper_mesh(s.hopper, s.mesh_shape.segments, s.mesh_shape.cell)
                                                    : box_mesh(s.box, s.mesh_shape.cell);
      for (std::size_t k = 0; k < surfaces.size(); ++k) {
        const TriangleMesh& mesh = surfaces[k].mesh;
        for (const auto& t : mesh.triangles)
          add({mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]]}, static_cast<int>(k));
      }
    }
    io::write_triangles_vtp(directory / "walls.vtp", points, corners, surface);
  }
}

// A window's fields as VTK image data: an r–z map in the x–z plane (y = 0), a slice at its
// y, a 2D plane in x–y; vectors padded to three components and tensors to nine, as VTK wants.
void write_fields(const fs::path& path, const FieldImage& image) {
  const FieldGridGeometry& g = image.grid;
  const bool plane = image.dimension == 2;
  const std::array<int, 3> points = plane ? std::array<int, 3>{g.columns, g.rows, 1} : std::array<int, 3>{g.columns, 1, g.rows};
  const std::array<double, 3> origin = plane ? std::array<double, 3>{g.first_lateral, g.first_height, 0.0}
                                             : std::array<double, 3>{g.first_lateral, g.slice_y, g.first_height};
  const int d = image.dimension;
  std::vector<std::vector<double>> padded;
  padded.reserve(image.arrays.size());  // the spans below point into it
  std::vector<io::ImageArray> arrays;
  for (const FieldArray& a : image.arrays) {
    if (a.components == 1 || d == 3) {
      arrays.push_back({a.name, a.components, a.values});
      continue;
    }
    const bool tensor = a.components == d * d;
    std::vector<double>& out = padded.emplace_back();
    for (std::size_t px = 0; px < g.pixels(); ++px)
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < (tensor ? 3 : 1); ++j) {
          const bool inside = i < d && (!tensor || j < d);
          out.push_back(inside ? a.values[px * a.components + (tensor ? i * d + j : i)] : 0.0);
        }
    arrays.push_back({a.name, tensor ? 9 : 3, out});
  }
  io::write_vti(path, points, origin, {g.spacing, g.spacing, g.spacing}, arrays);
}

// The first `count` particles as a snapshot writer sees them: with the fixed column when any is
// fixed, the image counters when the container is periodic.
template <int D>
io::SnapshotView view_of(const Particles<D>& p, std::size_t count, bool periodic) {
  const double* spin = nullptr;
  if constexpr (D == 2) spin = p.angular_velocity.data();
  else spin = p.angular_velocity.data()->c.data();
  return {D,
          count,
          {p.id.data(), count},
          {p.position.empty() ? nullptr : p.position.data()->c.data(), count * D},
          {p.velocity.empty() ? nullptr : p.velocity.data()->c.data(), count * D},
          {p.empty() ? nullptr : spin, count * (D == 2 ? 1 : 3)},
          {p.diameter.data(), count},
          {p.species.data(), count},
          std::any_of(p.fixed.begin(), p.fixed.begin() + count, [](char f) { return f != 0; })
              ? std::span<const char>(p.fixed.data(), count)
              : std::span<const char>(),
          periodic ? std::span<const std::int32_t>(p.image.empty() ? nullptr : p.image.data()->data(), 2 * count)
                   : std::span<const std::int32_t>()};
}

// The contacts of the last force pass: point, F_N, |F_t|, δ_t and δ_t/δ_max (Figs 10, 15).
template <int D>
std::string contacts_csv(const std::vector<ContactRecord<D>>& records) {
  std::string out = D == 2 ? "kind,a,b,x,y,normal_force,tangential_force,dt_x,dt_y,dt_ratio\n"
                           : "kind,a,b,x,y,z,normal_force,tangential_force,dt_x,dt_y,dt_z,dt_ratio\n";
  for (const auto& r : records) {
    const double ratio = r.displacement_limit > 0 ? norm(r.displacement) / r.displacement_limit : 0.0;
    out += fmt::format("{},{},{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g}\n", r.wall ? "wall" : "pair", r.a, r.b,
                       fmt::join(r.point.c, ","), r.elastic_normal, norm(r.tangential),
                       fmt::join(r.displacement.c, ","), ratio);
  }
  return out;
}

template void write_walls(const fs::path&, const Container<2>&, const Settings&);
template void write_walls(const fs::path&, const Container<3>&, const Settings&);
template <int D>
ContactLoads contact_loads(const Particles<D>& p, std::size_t count, const std::vector<ContactRecord<D>>& records) {
  ContactLoads loads{std::vector<std::int32_t>(count, 0), std::vector<double>(count, 0.0)};
  std::unordered_map<ParticleId, std::size_t> index;
  index.reserve(count);
  for (std::size_t i = 0; i < count; ++i) index.emplace(p.id[i], i);
  auto add = [&](ParticleId id, double force) {
    if (const auto found = index.find(id); found != index.end()) {
      ++loads.coordination[found->second];
      loads.normal_force[found->second] += force;
    }
  };
  for (const auto& r : records) {
    add(r.a, r.elastic_normal);
    if (!r.wall) add(static_cast<ParticleId>(r.b), r.elastic_normal);
  }
  return loads;
}

template io::SnapshotView view_of(const Particles<2>&, std::size_t, bool);
template io::SnapshotView view_of(const Particles<3>&, std::size_t, bool);
template std::string contacts_csv(const std::vector<ContactRecord<2>>&);
template std::string contacts_csv(const std::vector<ContactRecord<3>>&);
template ContactLoads contact_loads(const Particles<2>&, std::size_t, const std::vector<ContactRecord<2>>&);
template ContactLoads contact_loads(const Particles<3>&, std::size_t, const std::vector<ContactRecord<3>>&);

}  // namespace hopperdem
