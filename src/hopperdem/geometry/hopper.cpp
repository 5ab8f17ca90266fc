#include <algorithm>
#include <cmath>

#include "hopperdem/geometry/container.hpp"

namespace hopperdem {

namespace {

constexpr int kHopperSurface = 0;

}  // namespace

template <>
Container<2> build_hopper<2>(const HopperShape& s) {
  Container<2> c;
  c.kind = ContainerKind::hopper;
  c.geometry = hopper_geometry(s, 2);
  const double half_d = 0.5 * s.diameter, half_b = 0.5 * s.orifice;
  const double transition = c.transition_height();
  auto add = [&](const char* name, Vec2 a, Vec2 b, bool gate = false) {
    c.patches.push_back({name, Segment{a, b}, kHopperSurface, true, gate});
  };
  add("gate", {{-half_b, 0}}, {{half_b, 0}}, true);
  if (transition == 0.0) {
    add("base_left", {{-half_d, 0}}, {{-half_b, 0}});
    add("base_right", {{half_b, 0}}, {{half_d, 0}});
  } else {
    add("wedge_left", {{-half_b, 0}}, {{-half_d, transition}});
    add("wedge_right", {{half_b, 0}}, {{half_d, transition}});
  }
  add("wall_left", {{-half_d, transition}}, {{-half_d, s.height}});
  add("wall_right", {{half_d, transition}}, {{half_d, s.height}});
  c.lower = {{-half_d, 0}};
  c.upper = {{half_d, s.height}};
  return c;
}

template <>
Container<3> build_hopper<3>(const HopperShape& s) {
  Container<3> c;
  c.kind = ContainerKind::hopper;
  c.geometry = hopper_geometry(s, 3);
  const double radius = 0.5 * s.diameter, orifice_radius = 0.5 * s.orifice;
  const double transition = c.transition_height();
  auto add = [&](const char* name, RevolvedSegment r, bool gate = false) {
    c.patches.push_back({name, r, kHopperSurface, true, gate});
  };
  add("gate", {0.0, 0.0, orifice_radius, 0.0}, true);
  if (transition == 0.0) add("base", {orifice_radius, 0.0, radius, 0.0});
  else add("cone", {orifice_radius, 0.0, radius, transition});
  add("cylinder", {radius, transition, radius, s.height});
  c.lower = {{-radius, -radius, 0}};
  c.upper = {{radius, radius, s.height}};
  return c;
}

template <>
Container<2> build_box<2>(const BoxShape& s) {
  Container<2> c;
  c.kind = ContainerKind::box;
  c.box = s;
  c.geometry = box_geometry(s, 2);
  const double half_w = 0.5 * s.width;
  c.patches.push_back({"floor", Segment{{{-half_w, 0}}, {{half_w, 0}}}, kHopperSurface, true, false});
  c.patches.push_back({"wall_left", Segment{{{-half_w, 0}}, {{-half_w, s.height}}}, kHopperSurface, true, false});
  c.patches.push_back({"wall_right", Segment{{{half_w, 0}}, {{half_w, s.height}}}, kHopperSurface, true, false});
  c.lower = {{-half_w, 0}};
  c.upper = {{half_w, s.height}};
  return c;
}

template <>
Container<3> build_box<3>(const BoxShape& s) {
  Container<3> c;
  c.kind = ContainerKind::box;
  c.box = s;
  c.geometry = box_geometry(s, 3);
  const double hw = 0.5 * s.width, hd = 0.5 * s.depth, hh = 0.5 * s.height;
  const Vec3 ex{{1, 0, 0}}, ey{{0, 1, 0}}, ez{{0, 0, 1}};
  auto add = [&](const char* name, Rectangle r) { c.patches.push_back({name, r, kHopperSurface, true, false}); };
  add("floor", {{{0, 0, 0}}, ex, ey, hw, hd});
  add("wall_x_low", {{{-hw, 0, hh}}, ey, ez, hd, hh});
  add("wall_x_high", {{{hw, 0, hh}}, ey, ez, hd, hh});
  add("wall_y_low", {{{0, -hd, hh}}, ex, ez, hw, hh});
  add("wall_y_high", {{{0, hd, hh}}, ex, ez, hw, hh});
  c.lower = {{-hw, -hd, 0}};
  c.upper = {{hw, hd, s.height}};
  return c;
}

template <int D>
bool Container<D>::contains(const Vec<D>& x, double tolerance) const {
  const double h = x[D - 1];
  if (kind == ContainerKind::mesh) {  // across, the walls' bounding box; open above and below
    if (h < 0.0) return true;          // below the outlet: discharged, falling to removal
    for (int k = 0; k < D - 1; ++k)
      if (!periodic.along[k] && (x[k] < lower[k] - tolerance || x[k] > upper[k] + tolerance)) return false;
    return true;
  }
  if (kind == ContainerKind::box) {
    if (h < -tolerance) return false;
    for (int k = 0; k < D - 1; ++k)
      if (!periodic.along[k] && std::abs(x[k]) > 0.5 * (k == 0 ? box.width : box.depth) + tolerance) return false;
    return true;
  }
  if (h < 0.0) return true;  // below the outlet: discharged, falling to removal
  double lateral2 = 0.0;
  for (int k = 0; k < D - 1; ++k) lateral2 += x[k] * x[k];
  const double limit = half_width_at(std::min(h, geometry.height)) + tolerance;
  return lateral2 <= limit * limit;
}

template <int D>
void make_periodic(Container<D>& c, const PeriodicAxes& axes) {
  for (int k = 0; k < D - 1; ++k) {
    if (!axes.along(k)) continue;
    c.periodic.along[k] = true;
    c.periodic.lower[k] = c.lower[k];
    c.periodic.period[k] = c.upper[k] - c.lower[k];
  }
  // A wall in a boundary plane: all of it at the lower or the upper end of a periodic axis.
  auto on_seam = [&](const WallPatch<D>& patch) {
    const Bounds<D> b = patch.bounds();
    for (int k = 0; k < D - 1; ++k) {
      if (!c.periodic.along[k]) continue;
      const double tolerance = 1e-9 * c.periodic.period[k];
      for (const double end : {c.lower[k], c.upper[k]})
        if (std::abs(b.lower[k] - end) <= tolerance && std::abs(b.upper[k] - end) <= tolerance) return true;
    }
    return false;
  };
  std::erase_if(c.patches, on_seam);
}
template void make_periodic(Container<2>&, const PeriodicAxes&);
template void make_periodic(Container<3>&, const PeriodicAxes&);

template struct Container<2>;
template struct Container<3>;

}  // namespace hopperdem
