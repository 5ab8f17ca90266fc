#pragma once
// Walls made of triangles (a CAD model's STL surfaces, or the built-in shapes): each triangle
// a wall patch of its surface, and the triangles joined across gently folded edges grouped in
// smooth regions. How a sphere touching several triangles is one contact: see
// docs/ARCHITECTURE.md ("Mesh walls") and Engine::wall_forces.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "hopperdem/geometry/container.hpp"

namespace hopperdem {

// Corners and the triangles between them (by corner index: triangles that share an edge share
// its two corners, which is how the edges between them are found).
struct TriangleMesh {
  std::vector<Vec3> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;
};

// One named wall surface of a mesh container.
struct MeshSurface {
  std::string name;
  TriangleMesh mesh;
  bool gate = false;  // removed at t_open, as the analytic hoppers' gate
};

// The triangle's area (zero for a degenerate one).
double triangle_area(const TriangleMesh& mesh, std::size_t t);

// For each triangle, its smooth region: triangles are joined when they share an edge (two
// corners) and their planes differ by less than `feature_angle_degrees`. Windings need not
// agree (an STL file's often do not), so a fold is measured between the planes, not the
// oriented normals.
std::vector<int> smooth_regions(const TriangleMesh& mesh, double feature_angle_degrees);

// The built-in hoppers (mesh.shape), from the hopper's D, B, α and H and each shape's own
// measures; every flat face cut into cells of about `cell` σ, every circle a polygon.
enum class BuiltinShape { none, cone, pyramid, wedge, insert, eccentric, drum };
inline constexpr std::array<const char*, 7> kBuiltinShapeNames = {"none",   "cone",      "pyramid", "wedge",
                                                                  "insert", "eccentric", "drum"};
struct MeshShape {
  BuiltinShape kind = BuiltinShape::none;
  int segments = 64;             // corners of each circle
  double cell = 2.0;             // σ: the triangles' sides, about (long slivers cost wall candidates)
  double depth = 10.0;           // wedge, drum: the extent along y, between the flat end walls
  double insert_diameter = 0.0;  // insert: its base's diameter (0: D/2)
  double insert_height = 0.0;    // insert: the height of its base (0: the top of the cone)
  double insert_angle = 30.0;    // insert: its cone's half-angle from the vertical, degrees
  double eccentricity = 0.0;     // eccentric: the orifice centre's distance from the axis, along x
};

// The paper's 3D hopper (SPEC §5) as triangles: "walls" (the cylinder and the cone or flat
// base, sharing their corners where they meet) and "gate" (the disc over the orifice).
std::vector<MeshSurface> hopper_mesh(const HopperShape& shape, int segments, double cell = 2.0);

// The 3D box's floor and four walls as triangles, one surface "walls" (for walls.vtp).
std::vector<MeshSurface> box_mesh(const BoxShape& shape, double cell = 2.0);

// The shape's surfaces, each circle of `segments` corners:
// - cone: hopper_mesh;
// - pyramid: a square bin of side D over a square orifice of side B, walls at α;
// - wedge: plane flow, the 2D hopper's profile (slot B, width D, walls at α) extruded along y
//   over `depth`, with flat vertical end walls ("ends");
// - insert: the cone with an inverted cone on a closed base above the orifice ("insert");
// - eccentric: a flat-bottomed cylinder with its orifice off the axis by `eccentricity`;
// - drum: a closed cylinder of diameter D and length `depth` lying along y, its axis at height
//   D/2 (its lowest facet just above the outlet plane): its side ("drum") and its two discs
//   ("ends"), no outlet and no gate; what a rotating-drum run turns about its axis (a wall motion).
// The measures must make a hopper (session/scenario.cpp checks them: an orifice inside the base, ...).
std::vector<MeshSurface> builtin_mesh(const HopperShape& hopper, const MeshShape& shape);

// A mesh container's measures: a built-in shape's from the hopper's, else (STL files) those of
// the walls' bounding box, with no orifice known.
ContainerGeometry mesh_geometry(const HopperShape& hopper, const MeshShape& shape, const Vec3& lower, const Vec3& upper);

// A mesh container's walls near a horizontal slab, for placing new particles there: a point is
// admitted when it lies inside the walls (a horizontal ray from it crosses them an odd number
// of times: the container is open at the top and at the outlet, never across a slab) and at
// least `clearance` from every triangle.
class SlabWalls {
 public:
  // The active triangles reaching heights [low - margin, high + margin].
  SlabWalls(const Container<3>& container, double low, double high, double margin);
  bool admits(const Vec3& x, double clearance) const;

 private:
  std::vector<Triangle> triangles_;
  Vec3 direction_{};  // of the ray that counts the walls crossed (zero: periodic both ways)
};

// What is wrong with a mesh container's outlet (session/scenario refuses such a mesh), or "": the
// walls must enclose the outlet plane z = 0 laterally (a mesh placed above or below it, or a
// bare plate, does not), and a gate must cover the opening they leave there.
std::string outlet_problem(const Container<3>& container);

// The horizontal cross-sections of the region inside a mesh container's walls above the outlet
// plane (its measure below a height: the bulk density's volume, the slices'). Inside is where
// the filling places particles (SlabWalls), so an insert's inside is not. In each horizontal
// plane the walls' cuts bound that region: its area is the sum over the cuts of (p × q)_z / 2,
// each cut p → q with the region on its left (the divergence theorem in the plane, for the
// field (x, y)/2; summed over the heights, the divergence theorem for (x, y, 0)/2, whose flux
// through the horizontal caps vanishes). Which side of a triangle the region lies on: the
// triangles are turned alike across each edge they share with one other triangle, and each
// connected piece so turned the way probes beside its largest triangles find the region, so
// windings need not agree. The gate is left out (the region's bottom is the outlet plane it
// covers), and so is a piece with no inside on either side (a plate outside the walls).
SectionProfile granular_sections(const Container<3>& container);

// The container of these surfaces: one patch per triangle (degenerate triangles left out),
// the bounding box of all of them (and its measures), the cross-sections of the region inside them.
Container<3> build_mesh_container(const std::vector<MeshSurface>& surfaces, double feature_angle_degrees);

}  // namespace hopperdem
