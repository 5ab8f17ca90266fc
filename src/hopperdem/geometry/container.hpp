#pragma once
// Containers: the hopper of SPEC §5 and a plain rectangular box, as wall patches built from
// their measures (container_geometry.hpp); the rest of the engine sees wall patches.
#include <vector>

#include "hopperdem/geometry/container_geometry.hpp"
#include "hopperdem/geometry/periodic.hpp"
#include "hopperdem/geometry/section_profile.hpp"
#include "hopperdem/geometry/walls.hpp"

namespace hopperdem {

template <int D>
struct Container {
  ContainerKind kind = ContainerKind::hopper;
  BoxShape box;
  ContainerGeometry geometry;  // its measures, of whichever kind
  std::vector<WallPatch<D>> patches;
  Vec<D> lower{}, upper{};  // bounding box of the walls
  // Mesh: contacts with one smooth region whose normals are closer than the feature angle
  // (this is its cosine) are one contact.
  double feature_cosine = 1.0;
  // Mesh: the cross-sections of the region inside the walls (granular_sections in mesh.hpp),
  // computed once when it is built; the analytic shapes' measures are formulas.
  SectionProfile sections;
  // Periodic along some horizontal axes (make_periodic): the period is the walls' extent there.
  Periodicity<D> periodic;

  // The outlet plane is height 0 (a mesh's surfaces leave it open where the orifice is).
  bool has_outlet() const { return kind != ContainerKind::box; }
  double top() const { return kind == ContainerKind::mesh ? upper[D - 1] : geometry.height; }
  // Height of the top of the analytic hopper's converging section (0 for a flat bottom, a box
  // and a mesh, whose walls are its triangles).
  double transition_height() const { return kind == ContainerKind::hopper ? geometry.transition_height : 0.0; }
  // Inner half-width (hopper: radius or half-width; box: half-width along x; mesh: half its
  // width D) at height h ≥ 0.
  double half_width_at(double h) const {
    return kind == ContainerKind::mesh ? 0.5 * geometry.diameter : geometry.half_width_at(h);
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

// The container periodic along `axes` (a box or a mesh; session/scenario refuses a hopper's):
// the period along each is the walls' extent, and the walls that lie in a boundary plane across
// it (a box's side walls, a wedge's flat ends) are taken away, the particles meeting their
// images there instead.
template <int D>
void make_periodic(Container<D>& container, const PeriodicAxes& axes);

}  // namespace hopperdem
