#include "hopperdem/geometry/mesh.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <numeric>
#include <optional>
#include <tuple>
#include <variant>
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

namespace {

// Builds a surface face by face, each corner added once (by its position, to 1e-9 σ), so that
// faces built apart share the corners of their common edges, as a welded STL file's do.
class SurfaceBuilder {
 public:
  explicit SurfaceBuilder(double cell) : cell_(cell) {}

  // Cells along a length: about `cell` σ each, at least one.
  int cells(double length) const { return std::max(1, static_cast<int>(std::ceil(length / cell_ - 1e-9))); }

  // The four-sided face p00 p10 p11 p01 (planar: a rectangle or a trapezoid), cut into a
  // grid of cells, two triangles each: nu along p00 p10 and nv along p00 p01, or (0) as many
  // as the longer side needs. Faces that meet along an edge are cut alike along it, so no
  // corner of one lies on the other's edge.
  void quad(const Vec3& p00, const Vec3& p10, const Vec3& p11, const Vec3& p01, int nu = 0, int nv = 0) {
    if (nu == 0) nu = cells(std::max(norm(p10 - p00), norm(p11 - p01)));
    if (nv == 0) nv = cells(std::max(norm(p01 - p00), norm(p11 - p10)));
    auto at = [&](int i, int j) {
      const double u = static_cast<double>(i) / nu, v = static_cast<double>(j) / nv;
      return corner((1 - v) * ((1 - u) * p00 + u * p10) + v * ((1 - u) * p01 + u * p11));
    };
    for (int j = 0; j < nv; ++j)
      for (int i = 0; i < nu; ++i) cell(at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
  }

  // The band between two horizontal circles (centre, radius, height), each of `segments`
  // corners, cut into layers of about `cell` σ. A radius of 0 closes it to a point (a cone's
  // apex, a disc's centre).
  void band(const Vec3& centre_a, double radius_a, const Vec3& centre_b, double radius_b, int segments) {
    const double slant = std::hypot(radius_b - radius_a, centre_b[2] - centre_a[2]);
    const int layers = cells(std::max(slant, norm(centre_b - centre_a)));
    auto at = [&](int k, int j) {
      const double t = static_cast<double>(j) / layers, phi = 2.0 * std::numbers::pi * (k % segments) / segments;
      const double r = (1 - t) * radius_a + t * radius_b;
      return corner((1 - t) * centre_a + t * centre_b + Vec3{{r * std::cos(phi), r * std::sin(phi), 0.0}});
    };
    for (int j = 0; j < layers; ++j)
      for (int k = 0; k < segments; ++k) cell(at(k, j), at(k + 1, j), at(k + 1, j + 1), at(k, j + 1));
  }

  TriangleMesh mesh;

 private:
  std::uint32_t corner(const Vec3& x) {
    std::array<long long, 3> key;
    for (int k = 0; k < 3; ++k) key[k] = std::llround(x[k] * 1e9);
    const auto [it, added] = index_.try_emplace(key, static_cast<std::uint32_t>(mesh.vertices.size()));
    if (added) mesh.vertices.push_back(x);
    return it->second;
  }
  // Two triangles, or one where two corners are one (at an apex), or none.
  void cell(std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t d) {
    for (const std::array<std::uint32_t, 3>& t : {std::array{a, b, c}, std::array{a, c, d}})
      if (t[0] != t[1] && t[1] != t[2] && t[0] != t[2]) mesh.triangles.push_back(t);
  }

  double cell_;
  std::map<std::array<long long, 3>, std::uint32_t> index_;
};

Vec3 at(double x, double y, double z) { return {{x, y, z}}; }

// A cylinder of radius D/2 from height `from` to the top, and the cone (or flat ring) below
// it from the orifice circle about `centre` (eccentric: off the axis).
MeshSurface revolved_walls(const HopperShape& shape, const Vec3& centre, int segments, double cell) {
  const double radius = 0.5 * shape.diameter, transition = hopper_geometry(shape, 3).transition_height;
  SurfaceBuilder walls(cell);
  walls.band(centre, 0.5 * shape.orifice, at(0, 0, transition), radius, segments);
  walls.band(at(0, 0, transition), radius, at(0, 0, shape.height), radius, segments);
  return {"walls", std::move(walls.mesh), false};
}

MeshSurface disc_gate(const Vec3& centre, double radius, int segments, double cell) {
  SurfaceBuilder gate(cell);
  gate.band(centre, radius, centre, 0.0, segments);
  return {"gate", std::move(gate.mesh), true};
}

// The 2D hopper's profile: the half-widths B/2 (at height 0) and D/2 (from the top of the
// converging section up), and the heights of that top and of the walls' top.
struct Profile {
  double orifice, width, transition, height;
  explicit Profile(const HopperShape& s)
      : orifice(0.5 * s.orifice), width(0.5 * s.diameter), transition(hopper_geometry(s, 3).transition_height),
        height(s.height) {}
};

std::vector<MeshSurface> pyramid_mesh(const HopperShape& shape, double cell) {
  const Profile p(shape);
  SurfaceBuilder walls(cell), gate(cell);
  // Four sides, each turned a quarter from the last: the converging trapezoid and the wall above.
  for (int side = 0; side < 4; ++side) {
    auto turned = [side](double x, double y, double z) {
      for (int k = 0; k < side; ++k) std::tie(x, y) = std::pair{-y, x};
      return at(x, y, z);
    };
    walls.quad(turned(-p.orifice, -p.orifice, 0), turned(p.orifice, -p.orifice, 0),
               turned(p.width, -p.width, p.transition), turned(-p.width, -p.width, p.transition));
    walls.quad(turned(-p.width, -p.width, p.transition), turned(p.width, -p.width, p.transition),
               turned(p.width, -p.width, p.height), turned(-p.width, -p.width, p.height));
  }
  const int across = gate.cells(2.0 * p.width);  // the walls' cells along the orifice's edges
  gate.quad(at(-p.orifice, -p.orifice, 0), at(p.orifice, -p.orifice, 0), at(p.orifice, p.orifice, 0),
            at(-p.orifice, p.orifice, 0), across, across);
  return {{"walls", std::move(walls.mesh), false}, {"gate", std::move(gate.mesh), true}};
}

std::vector<MeshSurface> wedge_mesh(const HopperShape& shape, double depth, double cell) {
  const Profile p(shape);
  const double y = 0.5 * depth;
  SurfaceBuilder walls(cell), ends(cell), gate(cell);
  for (const double side : {-1.0, 1.0}) {
    walls.quad(at(side * p.orifice, -y, 0), at(side * p.orifice, y, 0), at(side * p.width, y, p.transition),
               at(side * p.width, -y, p.transition));
    walls.quad(at(side * p.width, -y, p.transition), at(side * p.width, y, p.transition),
               at(side * p.width, y, p.height), at(side * p.width, -y, p.height));
    ends.quad(at(-p.orifice, side * y, 0), at(p.orifice, side * y, 0), at(p.width, side * y, p.transition),
              at(-p.width, side * y, p.transition));
    ends.quad(at(-p.width, side * y, p.transition), at(p.width, side * y, p.transition),
              at(p.width, side * y, p.height), at(-p.width, side * y, p.height));
  }
  gate.quad(at(-p.orifice, -y, 0), at(p.orifice, -y, 0), at(p.orifice, y, 0), at(-p.orifice, y, 0),
            gate.cells(2.0 * p.width));  // the end walls' cells along its ends
  return {{"walls", std::move(walls.mesh), false},
          {"ends", std::move(ends.mesh), false},
          {"gate", std::move(gate.mesh), true}};
}

std::vector<MeshSurface> drum_mesh(const HopperShape& shape, int segments, double depth, double cell) {
  const double radius = 0.5 * shape.diameter, y = 0.5 * depth;
  SurfaceBuilder side(cell), ends(cell);
  // Built about z, then turned so that its axis is y, at height D/2, and by half a segment
  // about it: a flat facet at the bottom, and no edge at the axis' height (where a filling's
  // horizontal ray would run along one).
  side.band(at(0, 0, -y), radius, at(0, 0, y), radius, segments);
  for (const double end : {-y, y}) ends.band(at(0, 0, end), radius, at(0, 0, end), 0.0, segments);
  std::vector<MeshSurface> surfaces{{"drum", std::move(side.mesh), false}, {"ends", std::move(ends.mesh), false}};
  const double c = std::cos(std::numbers::pi / segments), s = std::sin(std::numbers::pi / segments);
  for (MeshSurface& surface : surfaces)
    for (Vec3& x : surface.mesh.vertices) x = at(c * x[0] - s * x[1], x[2], radius + s * x[0] + c * x[1]);
  return surfaces;
}

}  // namespace

std::vector<MeshSurface> hopper_mesh(const HopperShape& shape, int segments, double cell) {
  return {revolved_walls(shape, at(0, 0, 0), segments, cell), disc_gate(at(0, 0, 0), 0.5 * shape.orifice, segments, cell)};
}

std::vector<MeshSurface> box_mesh(const BoxShape& shape, double cell) {
  const double x = 0.5 * shape.width, y = 0.5 * shape.depth, z = shape.height;
  SurfaceBuilder walls(cell);
  walls.quad(at(-x, -y, 0), at(x, -y, 0), at(x, y, 0), at(-x, y, 0));  // the floor
  walls.quad(at(-x, -y, 0), at(x, -y, 0), at(x, -y, z), at(-x, -y, z));
  walls.quad(at(x, -y, 0), at(x, y, 0), at(x, y, z), at(x, -y, z));
  walls.quad(at(x, y, 0), at(-x, y, 0), at(-x, y, z), at(x, y, z));
  walls.quad(at(-x, y, 0), at(-x, -y, 0), at(-x, -y, z), at(-x, y, z));
  return {{"walls", std::move(walls.mesh), false}};
}

std::vector<MeshSurface> builtin_mesh(const HopperShape& hopper, const MeshShape& shape) {
  switch (shape.kind) {
    case BuiltinShape::none: return {};
    case BuiltinShape::cone: return hopper_mesh(hopper, shape.segments, shape.cell);
    case BuiltinShape::pyramid: return pyramid_mesh(hopper, shape.cell);
    case BuiltinShape::wedge: return wedge_mesh(hopper, shape.depth, shape.cell);
    case BuiltinShape::insert: {
      std::vector<MeshSurface> surfaces = hopper_mesh(hopper, shape.segments, shape.cell);
      const double radius = 0.5 * (shape.insert_diameter > 0.0 ? shape.insert_diameter : 0.5 * hopper.diameter);
      const double base = shape.insert_height > 0.0 ? shape.insert_height : hopper_geometry(hopper, 3).transition_height;
      const double apex = base + radius / std::tan(shape.insert_angle * std::numbers::pi / 180.0);
      SurfaceBuilder insert(shape.cell);
      insert.band(at(0, 0, base), radius, at(0, 0, apex), 0.0, shape.segments);
      insert.band(at(0, 0, base), radius, at(0, 0, base), 0.0, shape.segments);  // its closed base
      surfaces.push_back({"insert", std::move(insert.mesh), false});
      return surfaces;
    }
    case BuiltinShape::drum: return drum_mesh(hopper, shape.segments, shape.depth, shape.cell);
    case BuiltinShape::eccentric: {
      HopperShape flat = hopper;
      flat.half_angle = 90.0;
      const Vec3 centre = at(shape.eccentricity, 0, 0);
      return {revolved_walls(flat, centre, shape.segments, shape.cell),
              disc_gate(centre, 0.5 * hopper.orifice, shape.segments, shape.cell)};
    }
  }
  return {};
}

ContainerGeometry mesh_geometry(const HopperShape& hopper, const MeshShape& shape, const Vec3& lower, const Vec3& upper) {
  ContainerGeometry g;
  if (shape.kind == BuiltinShape::none) {  // STL files: the walls' bounding box, no orifice known
    g.dimension = 3;
    g.orifice_center = {0.5 * (lower[0] + upper[0]), 0.5 * (lower[1] + upper[1])};
    g.height = upper[2];
    g.diameter = upper[0] - lower[0];
    g.outline = {{0.5 * g.diameter, std::max(lower[2], 0.0)}, {0.5 * g.diameter, upper[2]}};
  } else if (shape.kind == BuiltinShape::drum) {  // closed: no orifice; its circle across the axis
    const double radius = 0.5 * hopper.diameter;
    g.dimension = 3;
    g.orifice_center = {0.0, 0.0};
    g.height = hopper.diameter;
    g.diameter = hopper.diameter;
    for (int k = 0; k <= 16; ++k) {  // from its lowest line up its side to its top
      const double phi = std::numbers::pi * k / 16;
      g.outline.push_back({radius * std::sin(phi), radius * (1.0 - std::cos(phi))});
    }
  } else if (shape.kind == BuiltinShape::eccentric) {  // a flat bottom, the orifice off the axis
    HopperShape flat = hopper;
    flat.half_angle = 90.0;
    g = hopper_geometry(flat, 3);
    g.orifice_center = {shape.eccentricity, 0.0};
    g.outline.front()[0] = std::abs(shape.eccentricity) + 0.5 * hopper.orifice;
  } else {  // the hopper's profile, revolved (cone, insert) or in the x–z plane (pyramid, wedge)
    g = hopper_geometry(hopper, 3);
  }
  g.kind = ContainerKind::mesh;
  return g;
}

SlabWalls::SlabWalls(const Container<3>& container, double low, double high, double margin) {
  // The ray's direction is horizontal and generic (1 radian from x), so that it passes through
  // no corner or edge of a mesh built on a grid or a circle, where a crossing would count twice;
  // across a periodic axis it would leave through the open boundary: then along the other axis.
  const bool x = container.periodic.along[0], y = container.periodic.along[1];
  direction_ = x && y ? Vec3{} : x ? Vec3{{0.0, 1.0, 0.0}} : y ? Vec3{{1.0, 0.0, 0.0}}
                                                                  : Vec3{{std::cos(1.0), std::sin(1.0), 0.0}};
  for (const WallPatch<3>& patch : container.patches) {
    const auto* triangle = std::get_if<Triangle>(&patch.shape);
    if (!patch.active || !triangle) continue;
    const Bounds<3> box = triangle->bounds();
    if (box.upper[2] >= low - margin && box.lower[2] <= high + margin) triangles_.push_back(*triangle);
  }
}

namespace {

// Whether the ray from x along `direction` meets the triangle (Möller–Trumbore: where it meets
// the plane, in the triangle's barycentric u, v; edges and corners count).
bool ray_meets(const Triangle& t, const Vec3& x, const Vec3& direction) {
  const Vec3 e1 = t.b - t.a, e2 = t.c - t.a, p = cross(direction, e2);
  const double det = dot(e1, p);
  if (std::abs(det) <= 1e-12 * norm(e1) * norm(e2)) return false;  // the ray runs along the plane
  const Vec3 s = x - t.a, q = cross(s, e1);
  const double u = dot(s, p) / det, v = dot(direction, q) / det;
  return u >= 0.0 && v >= 0.0 && u + v <= 1.0 && dot(e2, q) / det > 0.0;
}

}  // namespace

bool SlabWalls::admits(const Vec3& x, double clearance) const {
  const bool open_across = norm2(direction_) == 0.0;  // periodic along x and y: inside everywhere
  bool inside = false;
  for (const Triangle& t : triangles_) {
    if (norm2(t.nearest(x) - x) < clearance * clearance) return false;
    if (!open_across && ray_meets(t, x, direction_)) inside = !inside;
  }
  return inside || open_across;
}

std::string outlet_problem(const Container<3>& container) {
  constexpr double above = 0.25;  // σ: where the walls must enclose the outlet plane
  const SlabWalls walls(container, above, above, 0.0);
  std::vector<Triangle> floor, gate;  // what a particle falling through the plane may meet
  for (const WallPatch<3>& patch : container.patches)
    if (const auto* t = std::get_if<Triangle>(&patch.shape); t && t->bounds().lower[2] < above)
      (patch.is_gate ? gate : floor).push_back(*t);
  // Points on a lattice just above the plane, shifted off any grid a mesh may be built on.
  const Vec3 down{{0.0, 0.0, -1.0}};
  const double extent = std::max(container.upper[0] - container.lower[0], container.upper[1] - container.lower[1]);
  const double spacing = std::max(0.25, extent / 120.0), shift = 0.3183098861837907 * spacing;
  std::size_t inside = 0, opening = 0;
  std::optional<Vec3> leak;
  for (double x = container.lower[0] + shift; x < container.upper[0]; x += spacing)
    for (double y = container.lower[1] + shift; y < container.upper[1]; y += spacing) {
      const Vec3 point{{x, y, above}};
      if (!walls.admits(point, 0.0)) continue;
      ++inside;
      auto met = [&](const std::vector<Triangle>& ts) {
        return std::any_of(ts.begin(), ts.end(), [&](const Triangle& t) { return ray_meets(t, point, down); });
      };
      if (met(floor)) continue;
      ++opening;
      if (!gate.empty() && !leak && !met(gate)) leak = point;
    }
  if (inside == 0)
    return fmt::format("the walls leave the outlet plane open to the sides: just above it (z = {}) no point lies "
                       "inside them (they reach from z = {:.4g} to {:.4g}; the outlet plane is z = 0: move them with "
                       "offset)",
                       above, container.lower[2], container.upper[2]);
  if (leak)
    return fmt::format("the gate does not cover the outlet: particles would fall through the outlet plane at "
                       "({:.3g}, {:.3g}) while the gate is shut",
                       (*leak)[0], (*leak)[1]);
  if (opening == 0 && !gate.empty())
    return "the gate covers no outlet: the walls close the outlet plane everywhere, so nothing can discharge";
  return {};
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
  c.geometry = mesh_geometry({}, {}, c.lower, c.upper);
  c.sections = granular_sections(c);
  return c;
}

}  // namespace hopperdem
