// Mesh walls: the nearest point of a triangle, smooth regions, and spheres on triangulated
// walls against the same walls made analytic — one contact where a sphere touches several
// triangles at one point or in a shallow fold, and rolling across edges and corners as on a
// plane (5/7 g sin θ, no jump).
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <map>
#include <numbers>
#include <random>
#include <set>

#include "hopperdem/geometry/mesh.hpp"
#include "hopperdem/geometry/patch_grid.hpp"
#include "hopperdem/errors.hpp"
#include "hopperdem/session/scenario.hpp"
#include "hopperdem/io/stl.hpp"
#include "hopperdem/measure/wall_stress.hpp"
#include "hopperdem/sim/simulation.hpp"
#include "scenes.hpp"
#include "test_files.hpp"

namespace hopperdem {
namespace {

Vec3 at(double x, double y, double z) { return {{x, y, z}}; }

using scenes::floor_mesh;

TEST(Triangle, NearestPointIsTheClosestPointOfTheTriangle) {
  const Triangle t{at(0, 0, 0), at(2, 0, 0), at(0, 1, 0.5)};
  std::mt19937_64 random(1);
  std::uniform_real_distribution<double> u(-2.0, 3.0), w(0.0, 1.0);
  for (int trial = 0; trial < 2000; ++trial) {
    const Vec3 x = at(u(random), u(random), u(random));
    const Vec3 q = t.nearest(x);
    // On the triangle: its barycentric coordinates are in [0, 1] and it lies in the plane.
    const Vec3 n = cross(t.b - t.a, t.c - t.a);
    EXPECT_NEAR(dot(q - t.a, n), 0.0, 1e-12);
    // No sampled point of the triangle is nearer.
    for (int k = 0; k < 50; ++k) {
      double s = w(random), r = w(random);
      if (s + r > 1) s = 1 - s, r = 1 - r;
      const Vec3 sample = t.a + s * (t.b - t.a) + r * (t.c - t.a);
      EXPECT_LE(norm(q - x), norm(sample - x) + 1e-12);
    }
  }
  EXPECT_LT(norm(t.nearest(at(-1, -1, 0)) - t.a), 1e-15);                             // a corner's region
  EXPECT_LT(norm(t.nearest(at(1, -3, 0)) - at(1, 0, 0)), 1e-15);                      // an edge's
  EXPECT_LT(norm(t.nearest(at(0.5, -1.75, 4.125)) - at(0.5, 0.25, 0.125)), 1e-12);    // the face's
}

TEST(Mesh, SmoothRegionsJoinTrianglesFoldedLessThanTheFeatureAngle) {
  // Two triangles on the edge (0,0,0)–(0,1,0), the second folded up by `fold` degrees; the
  // second wound the other way round (STL files do that).
  auto pair = [](double fold) {
    const double f = fold * std::numbers::pi / 180;
    TriangleMesh m;
    m.vertices = {at(0, 0, 0), at(0, 1, 0), at(-1, 0.5, 0), at(std::cos(f), 0.5, std::sin(f))};
    m.triangles = {{0, 1, 2}, {0, 1, 3}};
    return m;
  };
  EXPECT_EQ(smooth_regions(pair(0), 15), (std::vector<int>{0, 0}));
  EXPECT_EQ(smooth_regions(pair(10), 15), (std::vector<int>{0, 0}));
  EXPECT_EQ(smooth_regions(pair(30), 15), (std::vector<int>{0, 1}));
  EXPECT_EQ(smooth_regions(floor_mesh(2, 4, 0.2), 15), std::vector<int>(32, 0));
}

TEST(Mesh, GridListsEveryTriangleASphereCanTouch) {
  const Container<3> c = build_mesh_container({{"floor", floor_mesh(5, 10, 0.3)}}, 15);
  const PatchGrid<3> grid(c.patches, 0.8);
  std::mt19937_64 random(2);
  std::uniform_real_distribution<double> u(-6, 6);
  for (int trial = 0; trial < 5000; ++trial) {
    const Vec3 x = at(u(random), u(random), 0.2 * u(random));
    const auto listed = grid.near(x);
    for (std::size_t w = 0; w < c.patches.size(); ++w)
      if (norm(c.patches[w].nearest(x) - x) < 0.8) {
        EXPECT_NE(std::find(listed.begin(), listed.end(), w), listed.end()) << "triangle " << w << " missed";
      }
  }
}

// A sphere pressed into walls, one step from rest without gravity: the force the walls put on
// it and how many contacts.
struct Touch {
  Vec3 force;
  std::size_t contacts;
};
Touch touch(const Settings& s, const Vec3& centre) {
  Simulation<3> sim(s);
  sim.add_particle(centre, Vec3{}, Vec3{}, 1.0);
  sim.record_contacts(Simulation<3>::Recording::all);
  sim.step();
  return {sim.particles().force[0], sim.contact_records().size()};
}

Settings mesh_box(std::vector<MeshSurface> surfaces) {
  Settings s = scenes::quiet_box(3);
  s.container = ContainerKind::mesh;
  s.mesh_surfaces = std::move(surfaces);
  return s;
}

// A sphere on the shared edge of two triangles: one contact with the force of a flat wall at
// the same distance, whether the triangles are coplanar or folded (ridge or valley) by less
// than the feature angle; a valley folded more is a corner, two contacts.
TEST(Mesh, SphereOnASharedEdgeFeelsOneContactWithTheForceOfAFlatWall) {
  const double h = 0.495;  // its centre's distance to the nearest wall point
  Settings flat = scenes::quiet_box(3);
  flat.box = {40, 40, 40};
  const Touch reference = touch(flat, at(0.3, 0.2, h));
  ASSERT_EQ(reference.contacts, 1u);
  ASSERT_GT(reference.force[2], 0.0);
  for (const double fold : {0.0, 5.0, -5.0, -40.0}) {  // > 0: ridge, < 0: valley
    const double f = fold * std::numbers::pi / 180;
    // Two rectangles of two triangles each, meeting along the y axis; the right one turned
    // about it by `fold` (down for a ridge, up for a valley).
    TriangleMesh m;
    m.vertices = {at(-3, -3, 0), at(0, -3, 0), at(0, 3, 0), at(-3, 3, 0),
                  at(3 * std::cos(f), -3, -3 * std::sin(f)), at(3 * std::cos(f), 3, -3 * std::sin(f))};
    m.triangles = {{0, 1, 2}, {0, 2, 3}, {1, 4, 5}, {1, 5, 2}};
    const Settings s = mesh_box({{"walls", m}});
    // Above the edge (a ridge: the edge is nearest on both faces), or on the valley's
    // bisector, h from both faces.
    const Vec3 centre = fold >= 0 ? at(0, 0.2, h) : at(-h * std::tan(0.5 * std::abs(f)), 0.2, h);
    const Touch t = touch(s, centre);
    if (fold > -15.0) {
      EXPECT_EQ(t.contacts, 1u) << "fold " << fold;
      EXPECT_NEAR(norm(t.force), norm(reference.force), 1e-12 * norm(reference.force)) << "fold " << fold;
    } else {
      EXPECT_EQ(t.contacts, 2u) << "fold " << fold;  // a real corner: one contact on each face
    }
  }
}

// Over a fine, irregular triangulation, with the CI law's long reach (many triangles within
// it, their nearest points all around the foot of the sphere): one contact, a flat wall's force.
TEST(Mesh, SphereOverAFineTriangulationFeelsOneContact) {
  Settings flat = scenes::quiet_box(3, ContinuousLaw{});
  flat.box = {40, 40, 40};
  Settings meshed = flat;
  meshed.container = ContainerKind::mesh;
  meshed.mesh_surfaces = {{"floor", floor_mesh(3, 30, 0.3)}};
  for (const double h : {0.45, 0.5, 0.55}) {
    const Touch reference = touch(flat, at(0.31, -0.17, h)), t = touch(meshed, at(0.31, -0.17, h));
    ASSERT_EQ(reference.contacts, 1u);
    EXPECT_EQ(t.contacts, 1u) << "h = " << h;
    EXPECT_NEAR(norm(t.force - reference.force), 0.0, 1e-12 * norm(reference.force)) << "h = " << h;
  }
}

// Over a convex feature the surface comes closest at one point: near the apex of a faceted
// cone (an insert's tip: 64 facets meet there) and over a face beside a convex edge, where
// the other facets' nearest points all lie on the facet below the sphere, it feels one
// contact, with a flat wall's force at its distance, also with the CI law's long reach.
TEST(Mesh, SphereNearAConvexApexOrEdgeFeelsOneContact) {
  Settings flat = scenes::quiet_box(3, ContinuousLaw{});
  flat.box = {40, 40, 40};
  MeshShape insert;
  insert.kind = BuiltinShape::insert;
  const std::vector<MeshSurface> shape = builtin_mesh({14.0, 6.0, 30.0, 50.0}, insert);
  const MeshSurface& cone = shape.back();  // the insert: apex at its highest corner
  Vec3 apex = cone.mesh.vertices[0];
  for (const Vec3& v : cone.mesh.vertices)
    if (v[2] > apex[2]) apex = v;
  Settings meshed = flat;
  meshed.container = ContainerKind::mesh;
  meshed.mesh_surfaces = {cone};
  const Container<3> container = build_mesh_container(meshed.mesh_surfaces, 15);
  for (const Vec3& offset : {at(0.03, 0.01, 0.5), at(0.2, -0.1, 0.45), at(-0.35, 0.2, 0.4)}) {
    const Vec3 centre = apex + offset;
    double h = INFINITY;
    for (const auto& patch : container.patches) h = std::min(h, norm(patch.nearest(centre) - centre));
    const Touch reference = touch(flat, at(0.3, 0.2, h)), t = touch(meshed, centre);
    EXPECT_EQ(t.contacts, 1u) << offset[0] << " " << offset[1];
    EXPECT_NEAR(norm(t.force), norm(reference.force), 1e-9 * norm(reference.force)) << offset[0] << " " << offset[1];
  }
  // A ridge folded 30°, the sphere over one face 0.2 from the edge.
  TriangleMesh ridge;
  const double f = 30 * std::numbers::pi / 180;
  ridge.vertices = {at(-3, -3, 0), at(0, -3, 0), at(0, 3, 0), at(-3, 3, 0),
                    at(3 * std::cos(f), -3, -3 * std::sin(f)), at(3 * std::cos(f), 3, -3 * std::sin(f))};
  ridge.triangles = {{0, 1, 2}, {0, 2, 3}, {1, 4, 5}, {1, 5, 2}};
  Settings ridged = mesh_box({{"ridge", ridge}});
  ridged.law = ContinuousLaw{};
  const Touch over_face = touch(ridged, at(-0.2, 0.1, 0.45));
  EXPECT_EQ(over_face.contacts, 1u);
  EXPECT_NEAR(norm(over_face.force), norm(touch(flat, at(0.3, 0.2, 0.45)).force), 1e-9 * norm(over_face.force));
}

// The force on each surface (an insert's load): spheres at rest on a triangulated floor put
// their weight on it, and nothing on a surface they do not touch.
TEST(Mesh, SpheresAtRestPutTheirWeightOnTheFloorSurface) {
  TriangleMesh roof = floor_mesh(3, 2);
  for (Vec3& x : roof.vertices) x[2] = 8.0;
  Settings s = mesh_box({{"floor", floor_mesh(3, 6, 0.2)}, {"roof", roof}});
  s.gravity = {0.0, 0.0, -1.0};
  s.wall_pair = {0.3, 0.37, 0.5, 0.5};
  Simulation<3> sim(s);
  double weight = 0;
  for (int i = -1; i <= 1; ++i)
    for (int j = -1; j <= 1; ++j) sim.add_particle(at(1.5 * i + 0.1, 1.5 * j, 0.499), Vec3{}, Vec3{}, 1.0);
  for (double m : sim.particles().mass) weight += m;
  sim.run_until(10.0);  // settled
  WallStress<3> stress(sim.container(), 1.0);
  sim.record_contacts(Simulation<3>::Recording::walls);
  for (int step = 0; step < 200; ++step) {
    sim.step();
    stress.add(sim.contact_records());
  }
  ASSERT_EQ(stress.surface_names(), (std::vector<std::string>{"floor", "roof"}));
  EXPECT_NEAR(stress.surface_force(0)[2], -weight, 1e-6 * weight);
  EXPECT_NEAR(norm(stress.surface_force(1)), 0.0, 1e-12);
  // Each triangle an element: their normal stresses times their areas are the weight, with no
  // shear on a level floor, and the roof's triangles carry nothing.
  double normal_load = 0, shear_load = 0, roof_load = 0;
  ASSERT_EQ(stress.elements().size(), 72u + 8u);
  for (const auto& e : stress.elements()) {
    (e.patch_name == "floor" ? normal_load : roof_load) += stress.normal_stress(e) * e.area;
    shear_load += std::abs(stress.tangential_stress(e)) * e.area;
  }
  EXPECT_NEAR(normal_load, weight, 1e-6 * weight);
  EXPECT_LT(shear_load, 1e-6 * weight);
  EXPECT_EQ(roof_load, 0.0);
}

// Rolling and sliding down a triangulated incline (tilted gravity on a triangulated floor,
// regular and irregular): step by step the same velocity and spin as on the analytic floor,
// so no jump where the sphere crosses an edge or a corner, and 5/7 g sin θ when rolling.
struct Track {
  std::vector<Vec3> velocity, spin;
};
Track roll(Settings s, double degrees) {
  const double theta = degrees * std::numbers::pi / 180.0;
  s.law = HookeLaw{2000.0};
  s.gravity = {std::sin(theta), 0.0, -std::cos(theta)};
  s.wall_pair = {0.3, 0.37, 0.5, 0.5};
  Simulation<3> sim(s);
  sim.add_particle(at(-30.0, 0.0, 0.5 - 0.5 * std::cos(theta) / 2000.0), Vec3{}, Vec3{}, 1.0);
  Track track;
  while (sim.time() < 8.0) {
    sim.step();
    track.velocity.push_back(sim.particles().velocity[0]);
    track.spin.push_back(sim.particles().angular_velocity[0]);
  }
  return track;
}

TEST(Mesh, SphereRollsAndSlidesAcrossTrianglesAsOnAPlane) {
  Settings flat = scenes::quiet_box(3);
  flat.box = {80, 80, 10};
  for (const double degrees : {30.0, 50.0}) {  // rolling (tan θ < 3.5 μ_w), sliding
    const Track reference = roll(flat, degrees);
    for (const double jitter : {0.0, 0.3}) {
      const Track track = roll(mesh_box({{"floor", floor_mesh(40, 40, jitter)}}), degrees);
      ASSERT_EQ(track.velocity.size(), reference.velocity.size());
      double worst = 0;
      for (std::size_t k = 0; k < track.velocity.size(); ++k)
        worst = std::max({worst, norm(track.velocity[k] - reference.velocity[k]), norm(track.spin[k] - reference.spin[k])});
      EXPECT_LT(worst, 1e-9) << degrees << "°, jitter " << jitter;
    }
    if (degrees == 30.0) {
      const double theta = degrees * std::numbers::pi / 180.0;
      const std::size_t from = reference.velocity.size() / 4, to = reference.velocity.size() - 1;
      const double dt = 8.0 / static_cast<double>(reference.velocity.size());
      const double a = (reference.velocity[to][0] - reference.velocity[from][0]) / (dt * static_cast<double>(to - from));
      EXPECT_NEAR(a, 5.0 / 7.0 * std::sin(theta), 0.005 * 5.0 / 7.0 * std::sin(theta));
    }
  }
}

// Each surface its own wall material: two spheres sliding down an incline side by side, one
// on each of two floor surfaces with μ_w 0.1 and 0.2, each at g (sin θ - μ_w cos θ).
TEST(Mesh, EachSurfaceSlidesWithItsOwnFriction) {
  const double theta = 40 * std::numbers::pi / 180;  // tan θ > 3.5 μ_w: both slide
  std::vector<MeshSurface> floors;
  for (const char* name : {"slippery", "rough"}) {
    TriangleMesh m = floor_mesh(20, 20, 0.2);
    for (Vec3& x : m.vertices) x[1] += floors.empty() ? -20 : 20;
    floors.push_back({name, m});
  }
  Settings s = mesh_box(floors);
  s.law = HookeLaw{2000.0};
  s.gravity = {std::sin(theta), 0.0, -std::cos(theta)};
  s.wall_pair = {0.6, 0.37, 0.5, 0.5};
  s.surface_pairs = {s.wall_pair, s.wall_pair};
  s.surface_pairs[0].friction = 0.1;
  s.surface_pairs[1].friction = 0.2;
  Simulation<3> sim(s);
  for (const double y : {-10.0, 10.0}) sim.add_particle(at(-15.0, y, 0.5 - 0.5 * std::cos(theta) / 2000.0), Vec3{}, Vec3{}, 1.0);
  sim.run_until(1.0);
  const Vec3 v0[2] = {sim.particles().velocity[0], sim.particles().velocity[1]};
  sim.run_until(4.0);
  for (int k = 0; k < 2; ++k) {
    const double mu = s.surface_pairs[k].friction, expected = std::sin(theta) - mu * std::cos(theta);
    EXPECT_NEAR((sim.particles().velocity[k][0] - v0[k][0]) / 3.0, expected, 0.005 * expected) << "mu_w " << mu;
  }
}

// A sliding gate is a moving wall: a sphere resting on it is dragged by friction until it
// rolls on it, at 2/7 of the gate's speed (angular momentum about the contact line is kept,
// m u R = I ω, and rolling means u + R ω = V), whatever the friction law; and the gate is gone
// once it has moved its own width.
TEST(Mesh, SphereOnASlidingGateRollsAtTwoSeventhsOfItsSpeed) {
  TriangleMesh plate = floor_mesh(10, 10, 0.2);  // 20 wide: it slides 20 before it is gone
  TriangleMesh far_floor = floor_mesh(40, 1);     // far below: the walls' bounds hold the sphere's way
  for (Vec3& x : far_floor.vertices) x[2] = -20;
  Settings s = mesh_box({{"gate", plate, true}, {"far", far_floor}});
  s.law = HookeLaw{2000.0};
  s.gravity = {0.0, 0.0, -1.0};
  s.wall_pair = {0.3, 0.37, 0.5, 0.5};
  s.open = 0.01;
  s.gate_speed = 0.5;
  s.gate_direction = {1.0, 0.0, 0.0};
  Simulation<3> sim(s);
  // Near the leading edge: the plate slides on under it, at 5/7 V relative (10 + 8 = 18 in 50).
  sim.add_particle(at(8.0, 0.3, 0.5 - 0.5 / 2000.0), Vec3{}, Vec3{}, 1.0);
  sim.run_until(2.0);  // slipping ends at V / (7/2 μ g) = 0.48
  EXPECT_NEAR(sim.particles().velocity[0][0], 2.0 / 7.0 * 0.5, 0.005 * 2.0 / 7.0 * 0.5);
  EXPECT_NEAR(sim.particles().position[0][2], 0.5, 0.01);  // on the plate all along
  sim.run_until(39.9);
  EXPECT_TRUE(sim.container().patches[0].active);
  EXPECT_NEAR(sim.container().patches[0].bounds().lower[0], -10.0 + 0.5 * (39.9 - 0.01), 0.01);
  sim.run_until(40.2);  // 20 / 0.5 after t_open
  EXPECT_FALSE(sim.container().patches[0].active);
}

// Oblique impacts without damping or friction, on a face (across the diagonal its two
// triangles share), on a convex edge and on a convex corner of a cube: the sphere leaves with
// the kinetic energy it came with (no energy gained where triangles meet).
TEST(Mesh, ObliqueImpactsOnFacesEdgesAndCornersGainNoEnergy) {
  // The cube [-2, 2]³ seen from outside, each face two triangles.
  TriangleMesh cube;
  for (int k = 0; k < 8; ++k) cube.vertices.push_back(at(k & 1 ? 2 : -2, k & 2 ? 2 : -2, k & 4 ? 2 : -2));
  cube.triangles = {{0, 1, 3}, {0, 3, 2}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
                    {2, 3, 7}, {2, 7, 6}, {0, 2, 6}, {0, 6, 4}, {1, 3, 7}, {1, 7, 5}};
  TriangleMesh far_floor = floor_mesh(20, 1);  // far below: the shots start within the walls' bounds
  for (Vec3& x : far_floor.vertices) x[2] = -20;
  Settings s = mesh_box({{"cube", cube}, {"far", far_floor}});
  s.law = HookeLaw{2000.0};
  s.step = 1e-4;  // the velocity-Verlet energy error of a collision, (ω Δt)²/8, below 1e-5
  struct Shot {
    const char* aim;
    Vec3 start, velocity;
  };
  const Shot shots[] = {{"face, across its diagonal", at(-1.0, -1.2, 3.0), at(1.0, 0.9, -1.0)},
                        {"edge", at(0.3, -3.0, 3.0), at(0.2, 1.0, -1.0)},
                        {"corner", at(3.0, 3.0, 3.0), at(-1.0, -0.9, -1.1)}};
  for (const Shot& shot : shots) {
    Simulation<3> sim(s);
    sim.add_particle(shot.start, shot.velocity, Vec3{}, 1.0);
    const double before = sim.engine().translational_kinetic_energy();
    bool touched = false;
    while (sim.time() < 3.0) {
      sim.step();
      touched = touched || norm(sim.particles().force[0]) > 0.0;
    }
    ASSERT_TRUE(touched) << shot.aim;
    const double after = sim.engine().translational_kinetic_energy() + sim.engine().rotational_kinetic_energy();
    EXPECT_NEAR(after, before, 1e-5 * before) << shot.aim;
  }
}

// A bed pressed into a box's floor, walls and corners: the triangulated box (each wall in
// 2σ cells) gives each sphere the same wall contacts and forces as the analytic box.
TEST(Mesh, BedInAMeshBoxHasTheContactsOfTheAnalyticBox) {
  Settings analytic = scenes::quiet_box(3);
  analytic.box = {8, 6, 10};
  // Floor and four walls, each a grid over the analytic rectangle.
  auto wall = [](const Vec3& origin, const Vec3& u, const Vec3& v) {
    TriangleMesh m = floor_mesh(0.5, 4);
    for (Vec3& x : m.vertices) x = origin + (x[0] + 0.5) * u + (x[1] + 0.5) * v;
    return m;
  };
  std::vector<MeshSurface> walls = {{"floor", wall(at(-4, -3, 0), at(8, 0, 0), at(0, 6, 0))},
                                    {"left", wall(at(-4, -3, 0), at(0, 6, 0), at(0, 0, 10))},
                                    {"right", wall(at(4, -3, 0), at(0, 6, 0), at(0, 0, 10))},
                                    {"front", wall(at(-4, -3, 0), at(8, 0, 0), at(0, 0, 10))},
                                    {"back", wall(at(-4, 3, 0), at(8, 0, 0), at(0, 0, 10))}};
  const Settings meshed = mesh_box(walls);
  auto bed = [](const Settings& s) {
    Simulation<3> sim(s);
    std::mt19937_64 random(7);
    std::uniform_real_distribution<double> x(-3.95, 3.95), y(-2.95, 2.95), z(0.1, 3.0);
    for (int n = 0; n < 600; ++n) sim.add_particle(at(x(random), y(random), z(random)), Vec3{}, Vec3{}, 0.9);
    sim.record_contacts(Simulation<3>::Recording::walls);
    sim.step();
    std::map<ParticleId, std::vector<Vec3>> forces;  // each sphere's wall forces
    for (const auto& c : sim.contact_records()) forces[c.a].push_back(c.force_on_a);
    return forces;
  };
  const auto reference = bed(analytic), triangulated = bed(meshed);
  ASSERT_GT(reference.size(), 100u);
  ASSERT_EQ(triangulated.size(), reference.size());
  std::size_t corners = 0;
  for (const auto& [id, f] : reference) {
    const auto& g = triangulated.at(id);
    ASSERT_EQ(g.size(), f.size()) << "sphere " << id;
    corners += f.size() > 1;
    for (const Vec3& force : f)  // the same forces, in any order
      EXPECT_TRUE(std::any_of(g.begin(), g.end(), [&](const Vec3& h) { return norm(h - force) < 1e-9 * norm(force); }))
          << "sphere " << id;
  }
  EXPECT_GT(corners, 0u);  // spheres in an edge of the box, two walls each
}

// The built-in shapes: below the top every edge is shared by two triangles (the surfaces meet
// without gaps or T-junctions; the insert is closed), and the walls are where the measures
// put them (points inside and outside, the nearest wall from the axis).
TEST(Mesh, BuiltInShapesAreClosedBelowTheTopWithTheirMeasures) {
  const HopperShape hopper{12.0, 6.0, 30.0, 30.0};
  struct Case {
    BuiltinShape kind;
    std::vector<Vec3> inside, outside;
    double axis_to_wall;  // from (0, 0, 29): the nearest wall
  };
  MeshShape shape;
  shape.depth = 8;
  shape.eccentricity = 2.5;
  const double insert_base = 3.0 / std::tan(30 * std::numbers::pi / 180);  // the cone's top
  const Case cases[] = {
      {BuiltinShape::cone, {at(0, 0, 0.6), at(5.4, 0, 20)}, {at(6.5, 0, 20), at(4.3, 4.3, 20)}, 6.0},
      {BuiltinShape::pyramid, {at(0, 0, 0.6), at(5.4, 5.4, 20)}, {at(6.5, 0, 20), at(3.3, 0, 0.2)}, 6.0},
      {BuiltinShape::wedge, {at(0, 3.4, 0.6), at(5.4, 3.4, 20)}, {at(0, 4.5, 20), at(3.3, 0, 0.2)}, 4.0},
      {BuiltinShape::insert, {at(0, 0, 0.6), at(4.5, 0, insert_base + 0.5)}, {at(0, 0, insert_base + 0.5)}, 6.0},
      {BuiltinShape::eccentric, {at(2.5, 0, 0.6), at(-5.4, 0, 0.6)}, {at(-2.5, 0, -0.2), at(6.5, 0, 5)}, 6.0}};
  for (const Case& c : cases) {
    shape.kind = c.kind;
    const std::vector<MeshSurface> surfaces = builtin_mesh(hopper, shape);
    const std::string name = kBuiltinShapeNames[static_cast<int>(c.kind)];
    std::map<std::array<long long, 6>, int> edges;  // by the corners' positions, of every surface
    for (const MeshSurface& surface : surfaces)
      for (std::size_t t = 0; t < surface.mesh.triangles.size(); ++t) {
        EXPECT_GT(triangle_area(surface.mesh, t), 0.0) << name;
        for (int k = 0; k < 3; ++k) {
          std::array<Vec3, 2> ends = {surface.mesh.vertices[surface.mesh.triangles[t][k]],
                                      surface.mesh.vertices[surface.mesh.triangles[t][(k + 1) % 3]]};
          if (ends[1].c < ends[0].c) std::swap(ends[0], ends[1]);
          std::array<long long, 6> key;
          for (int j = 0; j < 6; ++j) key[j] = std::llround(ends[j / 3][j % 3] * 1e6);
          ++edges[key];
        }
      }
    for (const auto& [key, uses] : edges)
      if (uses != 2) {
        EXPECT_TRUE(uses == 1 && key[2] == 30000000 && key[5] == 30000000) << name << ": an open edge";
      }
    EXPECT_EQ(std::count_if(surfaces.begin(), surfaces.end(), [](const MeshSurface& m) { return m.gate; }), 1) << name;
    const Container<3> container = build_mesh_container(surfaces, 15);
    const SlabWalls walls(container, 0.0, 30.0, 1.0);
    EXPECT_TRUE(container.contains(at(20, 0, -1), 0.0)) << name << ": below the outlet, falling, is no escape";
    EXPECT_FALSE(container.contains(at(20, 0, 1), 0.0)) << name;
    for (const Vec3& x : c.inside) EXPECT_TRUE(walls.admits(x, 0.5)) << name << " " << x[0] << " " << x[1] << " " << x[2];
    for (const Vec3& x : c.outside) EXPECT_FALSE(walls.admits(x, 0.0)) << name << " " << x[0] << " " << x[1] << " " << x[2];
    double nearest = INFINITY;
    for (const auto& patch : container.patches) nearest = std::min(nearest, norm(patch.nearest(at(0, 0, 29)) - at(0, 0, 29)));
    EXPECT_NEAR(nearest, c.axis_to_wall, 6.0 * (1 - std::cos(std::numbers::pi / shape.segments)) + 1e-9) << name;
  }
}

// Gradual and lattice filling in a mesh container (the pyramid): every particle placed, each
// inside the walls and clear of their reach when it is placed.
TEST(Mesh, GradualAndLatticeFillingPlaceParticlesInsideTheMesh) {
  for (const FillMethod method : {FillMethod::gradual, FillMethod::lattice}) {
    Settings s = scenes::small_hopper(3);
    s.container = ContainerKind::mesh;
    s.hopper.half_angle = 30.0;
    s.fill.method = method;
    s.fill.lattice_bottom = 1.0;
    s.mesh_shape.kind = BuiltinShape::pyramid;
    s.mesh_surfaces = builtin_mesh(s.hopper, s.mesh_shape);
    Simulation<3> sim(s);
    const SlabWalls walls(sim.container(), 0.0, s.hopper.height, 1.0);
    std::set<ParticleId> seen;
    auto check_new = [&] {
      const Particles<3>& p = sim.particles();
      for (std::size_t i = 0; i < p.size(); ++i)
        if (seen.insert(p.id[i]).second) {  // new: where it was placed
          EXPECT_TRUE(walls.admits(p.position[i], 0.5 * sim.engine().cutoff_ratio() * p.diameter[i] - 1e-9));
        }
    };
    for (check_new(); sim.phase() == Phase::fill; check_new()) sim.step();
    EXPECT_EQ(sim.inserted(), 300u);
    EXPECT_EQ(seen.size(), 300u);
  }
}

// The analytic hopper's forces per wall (issue 41: summary.json listed only "gate", the whole
// hopper's force under the gate's name): a bed at rest on the cone, the gate shut, puts its
// weight on the gate and the cone together, and nothing on the cylinder above it.
TEST(WallStress, AnAnalyticHoppersForcesComeWallByWall) {
  Settings s = scenes::small_hopper(3);
  s.hopper = {8.0, 4.0, 30.0, 20.0};
  s.fill.method = FillMethod::none;
  s.count = 0;
  Simulation<3> sim(s);
  double weight = 0;
  for (int i = -1; i <= 1; ++i)
    for (int j = -1; j <= 1; ++j) sim.add_particle(at(1.1 * i, 1.1 * j, 0.6), Vec3{}, Vec3{}, 1.0);
  for (double m : sim.particles().mass) weight += m;
  sim.run_until(5.0);  // settled on the gate and the cone
  WallStress<3> stress(sim.container(), 1.0);
  sim.record_contacts(Simulation<3>::Recording::walls);
  for (int step = 0; step < 200; ++step) {
    sim.step();
    stress.add(sim.contact_records());
  }
  ASSERT_EQ(stress.surface_names(), (std::vector<std::string>{"gate", "cone", "cylinder"}));
  EXPECT_NEAR(stress.surface_force(0)[2] + stress.surface_force(1)[2], -weight, 1e-3 * weight);
  EXPECT_LT(stress.surface_force(0)[2], 0.0);  // on the gate
  EXPECT_LT(stress.surface_force(1)[2], 0.0);  // and on the cone
  EXPECT_EQ(norm(stress.surface_force(2)), 0.0);
}

// Gradual filling of the analytic cone, steep to flat: each new particle clear of every wall's
// reach along the wall's normal. A horizontal margin put a 60° cone's particles 0.2 sigma into
// its wall (at 45°, 0.08), and a run of the CI law blew up filling (issue 41's cone sweep).
TEST(Filling, GradualFillingKeepsClearOfAConesWallAlongItsNormal) {
  for (const double half_angle : {30.0, 45.0, 60.0}) {
    Settings s = scenes::small_hopper(3);
    s.hopper.half_angle = half_angle;
    Simulation<3> sim(s);
    std::set<ParticleId> seen;
    double closest = INFINITY;
    auto check_new = [&] {
      const Particles<3>& p = sim.particles();
      for (std::size_t i = 0; i < p.size(); ++i)
        if (seen.insert(p.id[i]).second)
          for (const auto& patch : sim.container().patches)
            closest = std::min(closest, norm(patch.nearest(p.position[i]) - p.position[i]) -
                                            0.5 * sim.engine().cutoff_ratio() * p.diameter[i]);
    };
    for (check_new(); sim.phase() == Phase::fill; check_new()) sim.step();
    EXPECT_GT(seen.size(), 0u);
    EXPECT_GE(closest, -1e-9) << half_angle << " degrees: a particle placed inside a wall's reach";
  }
}

// --- STL files ---

namespace fs = std::filesystem;

// The unit square at height 0 as two triangles (a shared edge), written as STL.
const std::vector<std::array<Vec3, 3>> kSquare = {{at(0, 0, 0), at(1, 0, 0), at(1, 1, 0)},
                                                  {at(0, 0, 0), at(1, 1, 0), at(0, 1, 0)}};

std::string ascii_stl(const std::vector<std::array<Vec3, 3>>& triangles) {
  std::string text = "solid square\n";
  for (const auto& t : triangles) {
    text += "  facet normal 0 0 1\n    outer loop\n";
    for (const Vec3& x : t) text += "      vertex " + std::to_string(x[0]) + " " + std::to_string(x[1]) + " " + std::to_string(x[2]) + "\n";
    text += "    endloop\n  endfacet\n";
  }
  return text + "endsolid square\n";
}

std::string binary_stl(const std::vector<std::array<Vec3, 3>>& triangles, const std::string& header) {
  std::string bytes(80, '\0');
  std::memcpy(bytes.data(), header.data(), std::min<std::size_t>(header.size(), 80));
  const auto count = static_cast<std::uint32_t>(triangles.size());
  bytes.append(reinterpret_cast<const char*>(&count), 4);
  for (const auto& t : triangles) {
    const float normal[3] = {0, 0, 1};
    bytes.append(reinterpret_cast<const char*>(normal), 12);
    for (const Vec3& x : t) {
      const float corner[3] = {static_cast<float>(x[0]), static_cast<float>(x[1]), static_cast<float>(x[2])};
      bytes.append(reinterpret_cast<const char*>(corner), 12);
    }
    bytes.append(2, '\0');
  }
  return bytes;
}

class StlFile : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = test_support::own_test_directory();
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path write(const std::string& name, const std::string& bytes) {
    std::ofstream(dir_ / name, std::ios::binary) << bytes;
    return dir_ / name;
  }
  void expect_refused(const fs::path& file, const std::string& fragment) {
    try {
      io::read_stl(file);
      ADD_FAILURE() << "read " << file << " (expected: " << fragment << ")";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos) << e.what();
    }
  }
  fs::path dir_;
};

TEST_F(StlFile, AsciiAndBinaryGiveTheSameWeldedSquare) {
  // The binary file's header begins with "solid", as many exporters write it: still binary.
  for (const fs::path& file : {write("a.stl", ascii_stl(kSquare)), write("b.stl", binary_stl(kSquare, "solid x")),
                               write("c.stl", binary_stl(kSquare, "exported"))}) {
    io::StlReport report;
    const TriangleMesh mesh = io::read_stl(file, &report);
    EXPECT_EQ(report.binary, file.filename() != "a.stl");
    EXPECT_EQ(mesh.triangles.size(), 2u);
    EXPECT_EQ(mesh.vertices.size(), 4u) << "corners not welded";
    EXPECT_EQ(smooth_regions(mesh, 15), (std::vector<int>{0, 0})) << "no shared edge";
    EXPECT_NEAR(triangle_area(mesh, 0) + triangle_area(mesh, 1), 1.0, 1e-12);
  }
}

TEST_F(StlFile, DegenerateTrianglesAreDroppedAndCounted) {
  auto triangles = kSquare;
  triangles.push_back({at(0, 0, 0), at(1, 0, 0), at(2, 0, 0)});  // on a line: no area
  io::StlReport report;
  const TriangleMesh mesh = io::read_stl(write("d.stl", binary_stl(triangles, "x")), &report);
  EXPECT_EQ(mesh.triangles.size(), 2u);
  EXPECT_EQ(report.degenerate, 1u);
}

TEST_F(StlFile, BadFilesAreRefusedSayingWhy) {
  expect_refused(dir_ / "missing.stl", "no such file");
  const std::string binary = binary_stl(kSquare, "solid but binary");
  expect_refused(write("short.stl", binary.substr(0, binary.size() - 7)), "truncated or damaged binary STL");
  expect_refused(write("header.stl", binary_stl(kSquare, "x").substr(0, binary.size() - 50)), "declares 2 triangles");
  const std::string ascii = ascii_stl(kSquare);
  expect_refused(write("cut.stl", ascii.substr(0, ascii.size() / 2)), "does not end with 'endsolid'");
  expect_refused(write("tiny.stl", "hello"), "not an STL file");
  auto nan = kSquare;
  nan[1][2][0] = std::nan("");
  expect_refused(write("nan.stl", binary_stl(nan, "x")), "not a number");
  expect_refused(write("empty.stl", binary_stl({}, "x")), "no triangles");
}

// A scenario with [[mesh.surfaces]]: the STL file placed by scale, rotation and offset, the
// resolved settings (what a checkpoint keeps) read back to the same walls, and its faults
// named.
TEST_F(StlFile, ScenarioPlacesItsSurfacesAndRoundTrips) {
  write("square.stl", binary_stl(kSquare, "square"));
  write("bed.csv", "id,x,y,z,vx,vy,vz,wx,wy,wz,diameter\n1,1.0,2.0,10.6,0,0,0,0,0,0,1\n");
  const std::string text = R"(
[container]
kind = "mesh"
[mesh]
shape = "cone"
[[mesh.surfaces]]
name = "floor"
file = "square.stl"
scale = 4.0
rotation = [0, 0, 90]
offset = [2, 0, 10]
[fill]
method = "file"
[particles]
file = "bed.csv"
count = 1
[time]
open = 1
stop = 2
step = 0.0005
)";
  const io::Scenario scenario = io::parse_scenario(text + "[mesh.materials.floor]\nfriction = 0.12\n", "mesh.toml", {}, dir_);
  ASSERT_EQ(scenario.settings.container, ContainerKind::mesh);
  ASSERT_EQ(scenario.settings.surface_pairs.size(), 3u);  // the cone's walls and gate, the floor
  EXPECT_EQ(scenario.settings.surface_pairs[0], scenario.settings.wall_pair);
  EXPECT_EQ(scenario.settings.surface_pairs[2].friction, 0.12);
  EXPECT_EQ(scenario.settings.surface_pairs[2].displacement_ratio, scenario.settings.wall_pair.displacement_ratio);
  ASSERT_EQ(scenario.settings.mesh_surfaces.size(), 3u);
  const TriangleMesh& mesh = scenario.settings.mesh_surfaces[2].mesh;
  // (1, 1, 0) scaled to (4, 4, 0), turned a quarter about z to (-4, 4, 0), moved to (-2, 4, 10).
  const bool found = std::any_of(mesh.vertices.begin(), mesh.vertices.end(),
                                 [](const Vec3& x) { return norm(x - at(-2, 4, 10)) < 1e-12; });
  EXPECT_TRUE(found);
  const io::Scenario again = io::parse_scenario(io::resolved_as_toml(scenario), "resolved.toml");
  ASSERT_EQ(again.settings.mesh_surfaces.size(), 3u);
  EXPECT_EQ(again.settings.mesh_surfaces[2].name, "floor");
  EXPECT_EQ(again.settings.mesh_surfaces[2].mesh.vertices, mesh.vertices);
  EXPECT_EQ(again.settings.surface_pairs, scenario.settings.surface_pairs);
  // The sphere settles on the placed floor.
  Simulation<3> sim(scenario.settings);
  sim.run_until(2.0);
  EXPECT_NEAR(sim.particles().position[0][2], 10.5, 0.01);

  auto expect_refused = [&](const std::string& bad, const std::string& fragment) {
    try {
      io::parse_scenario(bad, "bad.toml", {}, dir_);
      ADD_FAILURE() << "accepted (expected: " << fragment << ")";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  const std::string surface = "[[mesh.surfaces]]\nfile = \"square.stl\"\n";
  const std::string rest = "[fill]\nmethod = \"file\"\n[particles]\nfile = \"bed.csv\"\n[time]\nstep = 0.0005\n";
  expect_refused("[container]\nkind = \"mesh\"\n" + rest, "needs its surfaces");
  expect_refused("[container]\nkind = \"mesh\"\n" + surface + "colour = 1\n" + rest, "unknown key 'colour'");
  expect_refused("[container]\nkind = \"mesh\"\n[[mesh.surfaces]]\nname = \"x\"\n" + rest, "without file");
  expect_refused("[container]\nkind = \"mesh\"\n" + surface + "scale = -1\n" + rest, "expected a number > 0");
  expect_refused("[container]\nkind = \"mesh\"\n[mesh]\nshape = \"eccentric\"\neccentricity = 3\n[hopper]\n"
                 "diameter = 12\norifice = 6\n",
                 "outside the base");
  expect_refused("[container]\nkind = \"mesh\"\n[mesh]\nshape = \"cone\"\n" + surface + "gate = true\n" + rest,
                 "has its gate");
  expect_refused("[mesh]\nshape = \"pyramid\"\n", "mesh.shape is only read with container.kind = \"mesh\"");
  expect_refused("[mesh]\ngate_speed = 1\n", "mesh.gate_speed = 1 slides a mesh's gate");
  expect_refused("[container]\nkind = \"mesh\"\n[mesh]\nshape = \"cone\"\ngate_direction = [0, 0, 0]\n" + rest,
                 "mesh.gate_direction = [0, 0, 0] must be three numbers, not all zero");
  expect_refused("[simulation]\ndimension = 2\n[container]\nkind = \"mesh\"\n" + surface + rest, "dimension = 3");
  expect_refused("[container]\nkind = \"mesh\"\n[[mesh.surfaces]]\nfile = \"none.stl\"\n" + rest, "no such file");
  expect_refused(surface + rest, "only read with container.kind = \"mesh\"");
  const std::string cone = "[container]\nkind = \"mesh\"\n[mesh]\nshape = \"cone\"\n";
  expect_refused(cone + surface + rest + "[mesh.materials.floor]\nfriction = 1\n",
                 "[mesh.materials.floor] names no surface (the surfaces: walls, gate, surface_0)");
  expect_refused(cone + surface + rest + "[mesh.materials.surface_0]\ngrip = 1\n",
                 "unknown key 'grip' in [mesh.materials.surface_0]");
  expect_refused(cone + surface + rest + "[mesh.materials.surface_0]\nfriction = -1\n", "expected a number >= 0");
  // Outlets: a bare plate, or a hopper placed above the outlet plane, leaves it open to the
  // sides; a gate smaller than the orifice lets particles through.
  const HopperShape paper{14.0, 9.0, 19.0, 50.0};
  const std::vector<MeshSurface> hopper = hopper_mesh(paper, 64);
  io::write_stl(dir_ / "walls.stl", hopper[0].mesh, "walls");
  io::write_stl(dir_ / "gate.stl", hopper[1].mesh, "gate");
  const std::string walls = "[container]\nkind = \"mesh\"\n[[mesh.surfaces]]\nfile = \"walls.stl\"\n";
  expect_refused("[container]\nkind = \"mesh\"\n" + surface + rest, "open to the sides");
  expect_refused(walls + "offset = [0, 0, 5]\n" + rest, "open to the sides: just above it (z = 0.25)");
  expect_refused(walls + "[[mesh.surfaces]]\nfile = \"square.stl\"\ngate = true\n" + rest,
                 "the gate does not cover the outlet");
  io::parse_scenario(walls + "[[mesh.surfaces]]\nfile = \"gate.stl\"\ngate = true\n" + rest, "good.toml", {}, dir_);
}

// The paper's hopper as meshes: the cylinder and the 19° cone each one smooth region (the
// facets' folds, 360°/128, are below the feature angle; the cone's turn into the cylinder is
// not), within the polygon's sag of the analytic walls, and the same after a round trip
// through an STL file.
TEST_F(StlFile, HopperAsMeshFollowsTheAnalyticWalls) {
  const HopperShape shape{14.0, 9.0, 19.0, 50.0};
  const std::vector<MeshSurface> surfaces = hopper_mesh(shape, 128);
  ASSERT_EQ(surfaces.size(), 2u);
  EXPECT_TRUE(surfaces[1].gate);
  const TriangleMesh& walls = surfaces[0].mesh;
  EXPECT_EQ(walls.triangles.size(), 2u * 128 * (4 + 22));  // layers of about 2σ: 4 on the cone, 22 on the cylinder
  const std::vector<int> region = smooth_regions(walls, 15);
  EXPECT_EQ(std::set<int>(region.begin(), region.end()).size(), 2u);  // cone, cylinder
  const Container<3> analytic = build_hopper<3>(shape), meshed = build_mesh_container(surfaces, 15);
  const double sag = 7.0 * (1 - std::cos(std::numbers::pi / 128));
  std::mt19937_64 random(4);
  std::uniform_real_distribution<double> u(-6.5, 6.5), h(0.5, 49.5);
  for (int trial = 0; trial < 300; ++trial) {
    const Vec3 x = at(u(random), u(random), h(random));
    if (!analytic.contains(x, -0.5)) continue;
    auto nearest = [&](const Container<3>& c) {
      double best = INFINITY;
      for (const auto& patch : c.patches)
        if (!patch.is_gate) best = std::min(best, norm(patch.nearest(x) - x));
      return best;
    };
    EXPECT_NEAR(nearest(meshed), nearest(analytic), sag + 1e-9) << x[0] << " " << x[1] << " " << x[2];
  }
  io::write_stl(dir_ / "walls.stl", walls, "walls");
  const TriangleMesh back = io::read_stl(dir_ / "walls.stl");
  EXPECT_EQ(back.triangles.size(), walls.triangles.size());
  EXPECT_EQ(back.vertices.size(), walls.vertices.size()) << "corners not welded";
}

}  // namespace
}  // namespace hopperdem
