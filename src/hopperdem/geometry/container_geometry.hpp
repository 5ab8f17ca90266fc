#pragma once
// The container's measures, worked out once from its shape: the orifice, the top of the
// converging section, the virtual apex and the wall's profile. The builders, the filling, the
// measurements and run.json read them here; this is the only code with hopper trigonometry.
// Coordinates: z up in 3D, y up in 2D ("vertical" below); the outlet plane is vertical = 0,
// the hopper axis is the vertical axis through the origin.
#include <array>
#include <optional>
#include <vector>

namespace hopperdem {

struct HopperShape {
  double diameter = 14.0;   // D
  double orifice = 9.0;     // B
  double half_angle = 90.0; // α in degrees from the vertical; 90 = flat bottom
  double height = 50.0;     // top of the vertical walls above the outlet plane
};

struct BoxShape {
  double width = 10.0;  // along x
  double depth = 10.0;  // along y (3D only)
  double height = 10.0;
};

// mesh: triangulated surfaces (geometry/mesh.hpp), 3D, their outlet plane at height 0; the
// theory lines of the measurements know the analytic hopper only.
enum class ContainerKind { hopper, box, mesh };
inline constexpr std::array<const char*, 3> kContainerKindNames = {"hopper", "box", "mesh"};

struct ContainerGeometry {
  ContainerKind kind = ContainerKind::hopper;
  int dimension = 3;
  std::optional<double> orifice_width;  // B (a box has none)
  std::vector<double> orifice_center;   // its horizontal coordinates (x, and y in 3D)
  double transition_height = 0.0;       // top of the converging section (0: a flat bottom)
  std::optional<double> virtual_apex;   // height of the cone's or wedge's apex, below the outlet
  double height = 0.0;                  // top of the walls
  double diameter = 0.0;                // D: the bin's width
  double half_angle = 90.0;             // α, degrees from the vertical
  // The right-hand wall in the vertical plane through the axis, (distance from the axis,
  // height), from the orifice's edge (a box: the axis) to the top.
  std::vector<std::array<double, 2>> outline;

  // Inner half-width (radius or half-width) at height h ≥ 0.
  double half_width_at(double h) const;
};

// The hopper of SPEC §5 (and the built-in meshes made from its measures) in 2D or 3D.
ContainerGeometry hopper_geometry(const HopperShape& shape, int dimension);
ContainerGeometry box_geometry(const BoxShape& shape, int dimension);

}  // namespace hopperdem
