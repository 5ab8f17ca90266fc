#include "hopperdem/geometry/container_geometry.hpp"

#include <cmath>
#include <numbers>

namespace hopperdem {

namespace {

double tangent_of(double degrees) { return std::tan(degrees * std::numbers::pi / 180.0); }

}  // namespace

double ContainerGeometry::half_width_at(double h) const {
  if (h >= transition_height) return 0.5 * diameter;
  return 0.5 * *orifice_width + h * tangent_of(half_angle);
}

ContainerGeometry hopper_geometry(const HopperShape& s, int dimension) {
  ContainerGeometry g;
  g.kind = ContainerKind::hopper;
  g.dimension = dimension;
  g.orifice_width = s.orifice;
  g.orifice_center.assign(dimension - 1, 0.0);
  g.height = s.height;
  g.diameter = s.diameter;
  g.half_angle = s.half_angle;
  const bool converging = s.half_angle < 90.0;
  if (converging) {
    g.transition_height = 0.5 * (s.diameter - s.orifice) / tangent_of(s.half_angle);
    g.virtual_apex = -(0.5 * s.orifice / tangent_of(s.half_angle));
  }
  g.outline = {{0.5 * s.orifice, 0.0}, {0.5 * s.diameter, g.transition_height}, {0.5 * s.diameter, s.height}};
  return g;
}

ContainerGeometry box_geometry(const BoxShape& s, int dimension) {
  ContainerGeometry g;
  g.kind = ContainerKind::box;
  g.dimension = dimension;
  g.orifice_center.assign(dimension - 1, 0.0);
  g.height = s.height;
  g.diameter = s.width;
  g.outline = {{0.0, 0.0}, {0.5 * s.width, 0.0}, {0.5 * s.width, s.height}};
  return g;
}

}  // namespace hopperdem
