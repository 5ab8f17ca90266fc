// A mesh container's measure below a height (the bulk density's and the slices' volume), from
// its triangles: the closed forms of the cone, pyramid, wedge and insert, meshed irregularly and
// wound every way; and the bulk density of one bed in the mesh cone and in the analytic one.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <numbers>
#include <random>

#include "hopperdem/geometry/mesh.hpp"
#include "hopperdem/measure/run_measurements.hpp"
#include "scenes.hpp"

namespace hopperdem {
namespace {

Vec3 at(double x, double y, double z) { return {{x, y, z}}; }

enum class Winding { as_built, reversed, mixed };
constexpr Winding kWindings[] = {Winding::as_built, Winding::reversed, Winding::mixed};
const char* winding_name(Winding w) {
  return w == Winding::as_built ? "as built" : w == Winding::reversed ? "reversed" : "mixed";
}

// Every triangle turned the other way round, or each at random (STL files' windings vary).
void rewind(std::vector<MeshSurface>& surfaces, Winding winding, std::mt19937_64& random) {
  for (MeshSurface& surface : surfaces)
    for (auto& t : surface.mesh.triangles)
      if (winding == Winding::reversed || (winding == Winding::mixed && random() % 2)) std::swap(t[1], t[2]);
}

// Each corner moved at random along the surface, keeping the shape: within its face where all
// its triangles lie in one plane, along the edge where they lie in two, not at all where in
// more (the polyhedron's corners, the orifice's rim). Corners at one place in several surfaces
// move together. `amount`: the largest move, as a share of the corner's shortest edge.
void jitter_along_surfaces(std::vector<MeshSurface>& surfaces, double amount, std::mt19937_64& random) {
  struct Corner {
    std::vector<Vec3> planes;  // unit normals of its triangles, one per plane
    double shortest_edge = INFINITY;
    Vec3 move{};
  };
  auto key = [](const Vec3& x) {
    std::array<long long, 3> k;
    for (int j = 0; j < 3; ++j) k[j] = std::llround(x[j] * 1e9);
    return k;
  };
  std::map<std::array<long long, 3>, Corner> corners;
  for (const MeshSurface& surface : surfaces)
    for (const auto& t : surface.mesh.triangles) {
      const Vec3 a = surface.mesh.vertices[t[0]], b = surface.mesh.vertices[t[1]], c = surface.mesh.vertices[t[2]];
      const Vec3 n = (1.0 / norm(cross(b - a, c - a))) * cross(b - a, c - a);
      for (int k = 0; k < 3; ++k) {
        const Vec3 x = surface.mesh.vertices[t[k]], next = surface.mesh.vertices[t[(k + 1) % 3]],
                   previous = surface.mesh.vertices[t[(k + 2) % 3]];
        Corner& corner = corners[key(x)];
        corner.shortest_edge = std::min({corner.shortest_edge, norm(next - x), norm(previous - x)});
        if (std::none_of(corner.planes.begin(), corner.planes.end(),
                         [&](const Vec3& m) { return std::abs(dot(m, n)) > 1 - 1e-9; }))
          corner.planes.push_back(n);
      }
    }
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (auto& [k, corner] : corners) {
    const double reach = amount * corner.shortest_edge;
    if (corner.planes.size() == 1) {
      Vec3 d = at(unit(random), unit(random), unit(random));
      d = d - dot(d, corner.planes[0]) * corner.planes[0];
      if (norm(d) > 1.0) d = (1.0 / norm(d)) * d;
      corner.move = reach * d;
    } else if (corner.planes.size() == 2) {
      const Vec3 line = cross(corner.planes[0], corner.planes[1]);
      corner.move = (reach * unit(random) / norm(line)) * line;
    }
  }
  for (MeshSurface& surface : surfaces)
    for (Vec3& x : surface.mesh.vertices) x += corners.at(key(x)).move;
}

// The area of a regular polygon of `segments` corners on the unit circle (a built-in circle).
double polygon_area(int segments) { return 0.5 * segments * std::sin(2 * std::numbers::pi / segments); }

// Volume below h of a frustum whose cross-sections are `area_factor` r² (π: circles, 4: squares
// of half-side r), r from r0 at height 0 growing by `slope` per height up to `r1`, then a prism.
double frustum_below(double h, double area_factor, double r0, double r1, double slope) {
  const double top = (r1 - r0) / slope, low = std::min(h, top), r = r0 + slope * low;
  return area_factor * (low / 3 * (r0 * r0 + r0 * r + r * r) + r1 * r1 * std::max(h - top, 0.0));
}

// Volume below h of an inverted cone on a base of radius r at height `base`, apex `height` above.
double cone_below(double h, double area_factor, double r, double base, double height) {
  const double above = std::clamp(base + height - h, 0.0, height), r_above = r * above / height;
  return area_factor / 3 * (r * r * height - r_above * r_above * above);
}

// The built-in shapes, each corner moved along its surface (the faceted shape stays, its corners
// at uneven heights) and wound three ways: below each height their measure is the closed form of
// the faceted shape (a cone's circles 64-gons), to rounding.
TEST(MeshVolume, JitteredBuiltInShapesHaveTheirClosedFormVolumes) {
  const HopperShape hopper{14.0, 6.0, 30.0, 50.0};
  const double slope = std::tan(30 * std::numbers::pi / 180), transition = 4 / slope;
  MeshShape shape;
  shape.depth = 8;
  shape.insert_diameter = 6;
  const double insert_rise = 3 / slope;  // a 30° insert of base 6 on the cone's top
  const double n_gon = polygon_area(shape.segments);
  struct Case {
    BuiltinShape kind;
    std::function<double(double)> volume_below;
  };
  const Case cases[] = {
      {BuiltinShape::cone, [&](double h) { return frustum_below(h, n_gon, 3, 7, slope); }},
      {BuiltinShape::pyramid, [&](double h) { return frustum_below(h, 4, 3, 7, slope); }},
      {BuiltinShape::wedge,  // its width times its depth, 8
       [&](double h) {
         const double low = std::min(h, transition), w = 6 + 2 * slope * low;
         return 8 * (low * (6 + w) / 2 + 14 * std::max(h - transition, 0.0));
       }},
      {BuiltinShape::insert,
       [&](double h) {
         return frustum_below(h, n_gon, 3, 7, slope) - cone_below(h, n_gon, 3, transition, insert_rise);
       }}};
  std::mt19937_64 random(11);
  for (const Case& c : cases) {
    shape.kind = c.kind;
    for (const Winding winding : kWindings) {
      std::vector<MeshSurface> surfaces = builtin_mesh(hopper, shape);
      jitter_along_surfaces(surfaces, 0.25, random);
      rewind(surfaces, winding, random);
      const Container<3> container = build_mesh_container(surfaces, 15);
      for (const double h : {0.8, 2.9, transition, 8.1, 11.7, 12.5, 23.0, 41.3}) {
        const double expected = c.volume_below(h);
        EXPECT_NEAR(container_measure_below(container, h), expected, 1e-9 * expected)
            << kBuiltinShapeNames[static_cast<int>(c.kind)] << ", " << winding_name(winding) << ", h = " << h;
      }
    }
  }
}

// A surface of revolution through the meridian's corners (radius, height), cut unevenly: rings
// 0.4σ to 2.4σ apart along each segment, each ring its own count of corners (`corners` to
// 1.4 × `corners`) at jittered angles, neighbouring rings zipped together by angle. A ring of
// radius 0 is one corner (an apex, the meridian's last); `closed` closes the first ring with a
// fan (a flat base). Wound consistently.
TriangleMesh uneven_revolution(const std::vector<std::pair<double, double>>& meridian, int corners, bool closed,
                               std::mt19937_64& random) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<std::pair<double, double>> rings = {meridian.front()};
  for (std::size_t k = 1; k < meridian.size(); ++k) {
    const auto [r0, z0] = meridian[k - 1];
    const auto [r1, z1] = meridian[k];
    const double length = std::hypot(r1 - r0, z1 - z0);
    std::vector<double> cuts;
    for (double s = 0.4 + 2.0 * unit(random); s < length - 0.4; s += 0.4 + 2.0 * unit(random))
      cuts.push_back(s / length);
    cuts.push_back(1.0);
    for (const double t : cuts) rings.emplace_back((1 - t) * r0 + t * r1, (1 - t) * z0 + t * z1);
  }
  TriangleMesh mesh;
  std::vector<std::vector<std::uint32_t>> ring_corners;
  std::vector<std::vector<double>> ring_angles;
  for (const auto& [r, z] : rings) {
    const int n = r > 0 ? corners + static_cast<int>(0.4 * corners * unit(random)) : 1;
    const double phase = 2 * std::numbers::pi * unit(random);
    std::vector<std::uint32_t> indices;
    std::vector<double> angles;
    for (int i = 0; i < n; ++i) {
      const double phi = phase + 2 * std::numbers::pi * (i + 0.6 * (unit(random) - 0.5)) / n;
      indices.push_back(static_cast<std::uint32_t>(mesh.vertices.size()));
      angles.push_back(phi);
      mesh.vertices.push_back(at(r * std::cos(phi), r * std::sin(phi), z));
    }
    ring_corners.push_back(indices);
    ring_angles.push_back(angles);
  }
  // Each angle's turn past `start`, in [start, start + 2π).
  auto past = [](double angle, double start) {
    const double turns = (angle - start) / (2 * std::numbers::pi);
    return start + 2 * std::numbers::pi * (turns - std::floor(turns));
  };
  for (std::size_t k = 0; k + 1 < rings.size(); ++k) {
    const auto &a = ring_corners[k], &b = ring_corners[k + 1];
    if (b.size() == 1) {  // a fan to the apex
      for (std::size_t i = 0; i < a.size(); ++i) mesh.triangles.push_back({a[i], a[(i + 1) % a.size()], b[0]});
      continue;
    }
    // Both rings' angles from a's first corner on, increasing (b's from its corner next past
    // it), each ring closed by its first corner a turn later; then zipped by the next angle.
    const double start = ring_angles[k][0];
    std::vector<double> along_a, along_b, b_past;
    for (const double phi : ring_angles[k]) along_a.push_back(past(phi, start));
    for (const double phi : ring_angles[k + 1]) b_past.push_back(past(phi, start));
    const std::size_t first_b = std::min_element(b_past.begin(), b_past.end()) - b_past.begin();
    for (std::size_t j = 0; j < b.size(); ++j) along_b.push_back(b_past[(first_b + j) % b.size()]);
    along_a.push_back(along_a[0] + 2 * std::numbers::pi);
    along_b.push_back(along_b[0] + 2 * std::numbers::pi);
    auto corner_b = [&](std::size_t j) { return b[(first_b + j) % b.size()]; };
    std::size_t i = 0, j = 0;
    while (i < a.size() || j < b.size()) {
      if (j == b.size() || (i < a.size() && along_a[i + 1] < along_b[j + 1])) {
        mesh.triangles.push_back({a[i], a[(i + 1) % a.size()], corner_b(j)});
        ++i;
      } else {
        mesh.triangles.push_back({a[i % a.size()], corner_b(j + 1), corner_b(j)});
        ++j;
      }
    }
  }
  if (closed) {
    const auto centre = static_cast<std::uint32_t>(mesh.vertices.size());
    mesh.vertices.push_back(at(0, 0, rings.front().second));
    const auto& ring = ring_corners.front();
    for (std::size_t i = 0; i < ring.size(); ++i)
      mesh.triangles.push_back({ring[(i + 1) % ring.size()], ring[i], centre});
  }
  return mesh;
}

// The paper's cone (D = 14, B = 9, 19°) as an unevenly cut surface, alone and with a closed
// 30° insert of base 6 above the orifice, wound three ways: within the polygons' sag (2e-4 of
// the measure) of the cone's closed form below each height.
TEST(MeshVolume, UnevenlyCutConeAndInsertHaveTheConesVolume) {
  const double slope = std::tan(19 * std::numbers::pi / 180), transition = 2.5 / slope;
  const double insert_base = 8.0, insert_rise = 3 / std::tan(30 * std::numbers::pi / 180);
  std::mt19937_64 random(5);
  for (const bool with_insert : {false, true})
    for (const Winding winding : kWindings) {
      std::vector<MeshSurface> surfaces = {
          {"walls", uneven_revolution({{4.5, 0.0}, {7.0, transition}, {7.0, 50.0}}, 260, false, random)},
          {"gate", uneven_revolution({{4.5, 0.0}, {0.0, 0.0}}, 260, false, random), true}};
      if (with_insert)
        surfaces.push_back(
            {"insert", uneven_revolution({{3.0, insert_base}, {0.0, insert_base + insert_rise}}, 200, true, random)});
      rewind(surfaces, winding, random);
      const Container<3> container = build_mesh_container(surfaces, 15);
      for (const double h : {0.6, 3.1, transition, 8.0, 9.2, 12.9, 30.4, 48.0}) {
        double expected = frustum_below(h, std::numbers::pi, 4.5, 7.0, slope);
        if (with_insert) expected -= cone_below(h, std::numbers::pi, 3.0, insert_base, insert_rise);
        EXPECT_NEAR(container_measure_below(container, h), expected, 1e-3 * expected)
            << (with_insert ? "with insert, " : "") << winding_name(winding) << ", h = " << h;
      }
    }
}

// One bed (a lattice of spheres filling the paper's mass-flow hopper to 20σ) in the analytic
// hopper and in the same hopper as 256-cornered triangles: the same free surface, bulk density
// and slice solid fractions (within the polygon's 1e-4).
TEST(MeshVolume, BulkDensityInAMeshConeIsTheAnalyticHoppers) {
  const HopperShape paper{14.0, 9.0, 19.0, 50.0};
  Settings analytic = scenes::quiet_box(3);
  analytic.container = ContainerKind::hopper;
  analytic.hopper = paper;
  analytic.fields.enabled = false;
  Settings meshed = analytic;
  meshed.container = ContainerKind::mesh;
  meshed.mesh_surfaces = hopper_mesh(paper, 256);
  std::mt19937_64 random(8);
  std::uniform_real_distribution<double> size(0.9, 1.0);
  std::vector<std::pair<Vec3, double>> bed;
  const Container<3> walls = build_hopper<3>(paper);
  for (double z = 0.5; z < 20; z += 1.0)
    for (double x = -6.5; x <= 6.5; x += 1.0)
      for (double y = -6.5; y <= 6.5; y += 1.0)
        if (std::hypot(x, y) <= walls.half_width_at(z) - 0.5) bed.push_back({at(x, y, z), size(random)});
  struct Measured {
    nlohmann::ordered_json summary;
    std::vector<Slice> slices;
  };
  auto measure = [&](const Settings& s) {
    Simulation<3> sim(s);
    for (const auto& [x, d] : bed) sim.add_particle(x, Vec3{}, Vec3{}, d);
    RunMeasurements<3> measurements(s, sim.container());
    measurements.analyse_static_bed(sim);
    Measured m;
    measurements.add_to_summary(m.summary, 0.0);
    m.slices = horizontal_slices(sim.particles(), sim.contact_records(), sim.container(), 2.0);
    return m;
  };
  const Measured a = measure(analytic), m = measure(meshed);
  const auto &a_bed = a.summary["measurement"], &m_bed = m.summary["measurement"];
  ASSERT_GT(bed.size(), 2000u);
  ASSERT_DOUBLE_EQ(m_bed["free_surface_height"].get<double>(), a_bed["free_surface_height"].get<double>());
  const double fraction = a_bed["bulk_solid_fraction"].get<double>();
  EXPECT_NEAR(m_bed["bulk_solid_fraction"].get<double>(), fraction, 1e-3 * fraction);
  const double density = a_bed["bulk_density"].get<double>();
  EXPECT_NEAR(m_bed["bulk_density"].get<double>(), density, 1e-3 * density);
  EXPECT_NEAR(m.summary["theory"]["janssen"]["bulk_density"].get<double>(), density, 1e-3 * density);
  ASSERT_EQ(m.slices.size(), a.slices.size());
  for (std::size_t k = 0; k < a.slices.size(); ++k)
    EXPECT_NEAR(m.slices[k].solid_fraction, a.slices[k].solid_fraction, 1e-3 * a.slices[k].solid_fraction)
        << "slice " << k << " from " << a.slices[k].height_low;
}

}  // namespace
}  // namespace hopperdem
