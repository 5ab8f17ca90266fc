#pragma once
// Containers: the hopper of SPEC §5 and a plain rectangular box. The builders here are the
// only code that knows hopper trigonometry; the rest of the engine sees wall patches.
// Coordinates: z up in 3D, y up in 2D ("vertical" below); the outlet plane is vertical = 0,
// the hopper axis is the vertical axis through the origin.
#include <cmath>
#include <numbers>
#include <vector>

#include "hopperdem/geometry/section_profile.hpp"
#include "hopperdem/geometry/walls.hpp"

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

template <int D>
struct Container {
  ContainerKind kind = ContainerKind::hopper;
  HopperShape hopper;
  BoxShape box;
  std::vector<WallPatch<D>> patches;
  Vec<D> lower{}, upper{};  // bounding box of the walls
  // Mesh: contacts with one smooth region whose normals are closer than the feature angle
  // (this is its cosine) are one contact.
  double feature_cosine = 1.0;
  // Mesh: the cross-sections of the region inside the walls (granular_sections in mesh.hpp),
  // computed once when it is built; the analytic shapes' measures are formulas.
  SectionProfile sections;

  // The outlet plane is height 0 (a mesh's surfaces leave it open where the orifice is).
  bool has_outlet() const { return kind != ContainerKind::box; }
  double top() const {
    return kind == ContainerKind::hopper ? hopper.height : kind == ContainerKind::box ? box.height : upper[D - 1];
  }
  // Height of the top of the converging section (0 for a flat bottom).
  double transition_height() const {
    if (kind != ContainerKind::hopper || hopper.half_angle >= 90.0) return 0.0;
    return 0.5 * (hopper.diameter - hopper.orifice) / std::tan(hopper.half_angle * std::numbers::pi / 180.0);
  }
  // Inner half-width (hopper: radius or half-width; box: half-width along x) at height h ≥ 0.
  double half_width_at(double h) const {
    if (kind == ContainerKind::box) return 0.5 * box.width;
    const double transition = transition_height();
    if (h >= transition) return 0.5 * hopper.diameter;
    return 0.5 * hopper.orifice + h * std::tan(hopper.half_angle * std::numbers::pi / 180.0);
  }
  // False if the centre x lies outside the walls by more than `tolerance` (an escape).
  bool contains(const Vec<D>& x, double tolerance) const;
  // Index of the (first) gate patch, or -1; a mesh's gate is all of its surface's triangles.
  int gate() const {
    for (std::size_t k = 0; k < patches.size(); ++k)
      if (patches[k].is_gate) return static_cast<int>(k);
    return -1;
  }
};

template <int D>
Container<D> build_hopper(const HopperShape& shape);
template <int D>
Container<D> build_box(const BoxShape& shape);

}  // namespace hopperdem
