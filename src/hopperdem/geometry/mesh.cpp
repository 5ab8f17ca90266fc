#include "hopperdem/geometry/mesh.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <numeric>
#include <utility>

namespace hopperdem {

namespace {

Vec3 corner(const TriangleMesh& mesh, std::size_t t, int k) { return mesh.vertices[mesh.triangles[t][k]]; }

Vec3 unit_normal(const TriangleMesh& mesh, std::size_t t) {
  const Vec3 n = cross(corner(mesh, t, 1) - corner(mesh, t, 0), corner(mesh, t, 2) - corner(mesh, t, 0));
  const double length = norm(n);
  return length > 0.0 ? (1.0 / length) * n : Vec3{};
}

// Disjoint sets of triangles (union by index, with path halving).
struct Regions {
  std::vector<int> parent;
  explicit Regions(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int root(int t) {
    while (parent[t] != t) t = parent[t] = parent[parent[t]];
    return t;
  }
  void join(int a, int b) {
    a = root(a);
    b = root(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

}  // namespace

double triangle_area(const TriangleMesh& mesh, std::size_t t) {
  return 0.5 * norm(cross(corner(mesh, t, 1) - corner(mesh, t, 0), corner(mesh, t, 2) - corner(mesh, t, 0)));
}

std::vector<int> smooth_regions(const TriangleMesh& mesh, double feature_angle_degrees) {
  const std::size_t n = mesh.triangles.size();
  const double smooth = std::cos(feature_angle_degrees * std::numbers::pi / 180.0);
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::vector<int>> edges;  // corners → triangles
  for (std::size_t t = 0; t < n; ++t)
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = mesh.triangles[t][k], b = mesh.triangles[t][(k + 1) % 3];
      edges[{std::min(a, b), std::max(a, b)}].push_back(static_cast<int>(t));
    }
  Regions regions(n);
  for (const auto& [corners, sharing] : edges)
    for (std::size_t i = 0; i + 1 < sharing.size(); ++i)
      for (std::size_t j = i + 1; j < sharing.size(); ++j)
        if (std::abs(dot(unit_normal(mesh, sharing[i]), unit_normal(mesh, sharing[j]))) > smooth)
          regions.join(sharing[i], sharing[j]);
  // Numbered 0, 1, ... in order of each region's first triangle.
  std::vector<int> number(n, -1), region(n);
  int next = 0;
  for (std::size_t t = 0; t < n; ++t) {
    const int r = regions.root(static_cast<int>(t));
    if (number[r] < 0) number[r] = next++;
    region[t] = number[r];
  }
  return region;
}

std::vector<MeshSurface> hopper_mesh(const HopperShape& shape, int segments) {
  const double radius = 0.5 * shape.diameter, orifice = 0.5 * shape.orifice;
  Container<3> analytic = build_hopper<3>(shape);
  const double transition = analytic.transition_height();
  // Rings of corners: (radius, height) of each, bottom to top; quads between neighbours.
  const std::vector<std::pair<double, double>> rings = {{orifice, 0.0}, {radius, transition}, {radius, shape.height}};
  MeshSurface walls{"walls", {}, false}, gate{"gate", {}, true};
  auto ring = [&](TriangleMesh& mesh, double r, double z) {
    const auto first = static_cast<std::uint32_t>(mesh.vertices.size());
    for (int k = 0; k < segments; ++k) {
      const double phi = 2.0 * std::numbers::pi * k / segments;
      mesh.vertices.push_back({{r * std::cos(phi), r * std::sin(phi), z}});
    }
    return first;
  };
  std::vector<std::uint32_t> starts;
  for (const auto& [r, z] : rings) starts.push_back(ring(walls.mesh, r, z));
  for (std::size_t band = 0; band + 1 < starts.size(); ++band)
    for (int k = 0; k < segments; ++k) {
      const std::uint32_t a = starts[band] + k, b = starts[band] + (k + 1) % segments;
      const std::uint32_t c = starts[band + 1] + (k + 1) % segments, d = starts[band + 1] + k;
      walls.mesh.triangles.push_back({a, b, c});
      walls.mesh.triangles.push_back({a, c, d});
    }
  const std::uint32_t rim = ring(gate.mesh, orifice, 0.0);
  gate.mesh.vertices.push_back({{0.0, 0.0, 0.0}});
  const auto centre = static_cast<std::uint32_t>(gate.mesh.vertices.size() - 1);
  for (int k = 0; k < segments; ++k) gate.mesh.triangles.push_back({centre, rim + k, rim + (k + 1) % segments});
  return {walls, gate};
}

Container<3> build_mesh_container(const std::vector<MeshSurface>& surfaces, double feature_angle_degrees) {
  Container<3> c;
  c.kind = ContainerKind::mesh;
  c.feature_cosine = std::cos(feature_angle_degrees * std::numbers::pi / 180.0);
  int regions_before = 0;
  bool first = true;
  Bounds<3> all{};
  for (std::size_t s = 0; s < surfaces.size(); ++s) {
    const TriangleMesh& mesh = surfaces[s].mesh;
    const std::vector<int> region = smooth_regions(mesh, feature_angle_degrees);
    int regions = 0;
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
      regions = std::max(regions, region[t] + 1);
      if (triangle_area(mesh, t) <= 0.0) continue;
      WallPatch<3> patch{surfaces[s].name, Triangle{corner(mesh, t, 0), corner(mesh, t, 1), corner(mesh, t, 2)},
                         static_cast<int>(s), true, surfaces[s].gate};
      patch.smooth_region = regions_before + region[t];
      patch.plane_normal = unit_normal(mesh, t);
      if (first) all = patch.bounds(), first = false;
      all.include(patch.bounds());
      c.patches.push_back(std::move(patch));
    }
    regions_before += regions;
  }
  c.lower = all.lower;
  c.upper = all.upper;
  return c;
}

}  // namespace hopperdem
