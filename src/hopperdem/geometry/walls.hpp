#pragma once
// Walls as a closed set of analytic primitives answering one query: the nearest point of
// the patch to a particle centre (edges and rims included, SPEC §4).
//   2D: Segment.   3D: RevolvedSegment (a segment in the (ρ, z) meridian half-plane swept
//   about the z axis: a disc, annulus, cylinder or cone frustum), Rectangle (box walls).
#include <algorithm>
#include <cmath>
#include <string>
#include <variant>
#include <vector>

#include "hopperdem/math/vec.hpp"

namespace hopperdem {

// Nearest point of segment [a, b] to x (any dimension).
template <int D>
[[gnu::always_inline]] inline Vec<D> nearest_on_segment(const Vec<D>& a, const Vec<D>& b, const Vec<D>& x) {
  const Vec<D> ab = b - a;
  const double length2 = norm2(ab);
  const double t = length2 > 0.0 ? std::clamp(dot(x - a, ab) / length2, 0.0, 1.0) : 0.0;
  return a + t * ab;
}

// Each primitive also answers `may_touch(x, reach)`: a cheap bounding test, false only when
// the patch is certainly farther than `reach` from x, so the wall loop skips most patches
// without computing a nearest point.
template <int D>
bool within_box(const Vec<D>& x, const Vec<D>& a, const Vec<D>& b, double reach) {
  for (int k = 0; k < D; ++k)
    if (x[k] < std::min(a[k], b[k]) - reach || x[k] > std::max(a[k], b[k]) + reach) return false;
  return true;
}

struct Segment {
  Vec2 a, b;
  Vec2 nearest(const Vec2& x) const { return nearest_on_segment(a, b, x); }
  bool may_touch(const Vec2& x, double reach) const { return within_box(x, a, b, reach); }
};

// Surface of revolution about the z axis of the meridian segment (ρ0, z0)–(ρ1, z1), ρ ≥ 0.
struct RevolvedSegment {
  double rho0, z0, rho1, z1;
  Vec3 nearest(const Vec3& x) const {
    const double rho = std::sqrt(x[0] * x[0] + x[1] * x[1]);  // hypot's overflow care is a libm call
    const Vec2 q = nearest_on_segment(Vec2{{rho0, z0}}, Vec2{{rho1, z1}}, Vec2{{rho, x[2]}});
    // On the axis every azimuth is as near: take +x.
    const double cos_phi = rho > 0.0 ? x[0] / rho : 1.0;
    const double sin_phi = rho > 0.0 ? x[1] / rho : 0.0;
    return {{q[0] * cos_phi, q[0] * sin_phi, q[1]}};
  }
  bool may_touch(const Vec3& x, double reach) const {
    if (x[2] < std::min(z0, z1) - reach || x[2] > std::max(z0, z1) + reach) return false;
    const double inner = std::max(std::min(rho0, rho1) - reach, 0.0), outer = std::max(rho0, rho1) + reach;
    const double rho2 = x[0] * x[0] + x[1] * x[1];
    return rho2 >= inner * inner && rho2 <= outer * outer;
  }
};

// Rectangle centred at `center` spanned by unit vectors u, v with half-extents.
struct Rectangle {
  Vec3 center, u, v;
  double half_u, half_v;
  Vec3 nearest(const Vec3& x) const {
    const Vec3 d = x - center;
    return center + std::clamp(dot(d, u), -half_u, half_u) * u + std::clamp(dot(d, v), -half_v, half_v) * v;
  }
  bool may_touch(const Vec3& x, double reach) const {
    const Vec3 d = x - center;
    const Vec3 normal = cross(u, v);
    return std::abs(dot(d, normal)) <= reach && std::abs(dot(d, u)) <= half_u + reach &&
           std::abs(dot(d, v)) <= half_v + reach;
  }
};

template <int D>
using WallShape = std::conditional_t<D == 2, std::variant<Segment>, std::variant<RevolvedSegment, Rectangle>>;

template <int D>
struct WallPatch {
  std::string name;
  WallShape<D> shape;
  int surface = 0;     // patches of one surface share edges (SPEC §4)
  bool active = true;  // the gate is switched off at t_open
  bool is_gate = false;

  Vec<D> nearest(const Vec<D>& x) const {
    return visit([&](const auto& s) { return s.nearest(x); });
  }
  bool may_touch(const Vec<D>& x, double reach) const {
    return visit([&](const auto& s) { return s.may_touch(x, reach); });
  }

 private:
  // std::visit, by hand: GCC called through a table for every candidate patch.
  template <class F>
  auto visit(F&& f) const {
    if constexpr (std::variant_size_v<WallShape<D>> == 1) return f(*std::get_if<0>(&shape));
    else return shape.index() == 0 ? f(*std::get_if<0>(&shape)) : f(*std::get_if<1>(&shape));
  }
};

}  // namespace hopperdem
