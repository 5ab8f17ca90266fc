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

// The paper's 3D hopper (SPEC §5) as triangles: "walls" (the cylinder and the cone or flat
// base, sharing their corners where they meet) and "gate" (the disc over the orifice), each
// circle a polygon of `segments` corners on it.
std::vector<MeshSurface> hopper_mesh(const HopperShape& shape, int segments);

// The container of these surfaces: one patch per triangle (degenerate triangles left out),
// the bounding box of all of them.
Container<3> build_mesh_container(const std::vector<MeshSurface>& surfaces, double feature_angle_degrees);

}  // namespace hopperdem
