#pragma once
// Walls as a closed set of primitives answering one query: the nearest point of the patch to
// a particle centre (edges and rims included, SPEC §4).
//   2D: Segment.   3D: RevolvedSegment (a segment in the (ρ, z) meridian half-plane swept
//   about the z axis: a disc, annulus, cylinder or cone frustum), Rectangle (box walls),
//   Triangle (one face of a mesh wall).
#include <algorithm>
#include <cmath>
#include <initializer_list>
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
// without computing a nearest point; and `bounds()`, its bounding box (the patch grid).
template <int D>
bool within_box(const Vec<D>& x, const Vec<D>& a, const Vec<D>& b, double reach) {
  for (int k = 0; k < D; ++k)
    if (x[k] < std::min(a[k], b[k]) - reach || x[k] > std::max(a[k], b[k]) + reach) return false;
  return true;
}

template <int D>
struct Bounds {
  Vec<D> lower, upper;
  // Grows to hold `other` too.
  void include(const Bounds& other) {
    for (int k = 0; k < D; ++k) {
      lower[k] = std::min(lower[k], other.lower[k]);
      upper[k] = std::max(upper[k], other.upper[k]);
    }
  }
};

template <int D>
Bounds<D> bounds_of(std::initializer_list<Vec<D>> corners) {
  Bounds<D> box{*corners.begin(), *corners.begin()};
  for (const Vec<D>& x : corners) box.include({x, x});
  return box;
}

struct Segment {
  Vec2 a, b;
  Vec2 nearest(const Vec2& x) const { return nearest_on_segment(a, b, x); }
  bool may_touch(const Vec2& x, double reach) const { return within_box(x, a, b, reach); }
  Bounds<2> bounds() const { return bounds_of<2>({a, b}); }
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
  Bounds<3> bounds() const {
    const double rho = std::max(rho0, rho1);
    return {{{-rho, -rho, std::min(z0, z1)}}, {{rho, rho, std::max(z0, z1)}}};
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
  Bounds<3> bounds() const {
    const Vec3 su = half_u * u, sv = half_v * v;
    return bounds_of<3>({center - su - sv, center - su + sv, center + su - sv, center + su + sv});
  }
};

// A triangle (a, b, c) of a mesh wall. The nearest point is found by the region of the
// triangle's plane that x projects into: a corner, an edge or the face (the Voronoi regions of
// Ericson, Real-Time Collision Detection §5.1.5), so it is exact on edges and corners too.
struct Triangle {
  Vec3 a, b, c;
  Vec3 nearest(const Vec3& x) const {
    const Vec3 ab = b - a, ac = c - a, ax = x - a;
    const double d1 = dot(ab, ax), d2 = dot(ac, ax);
    if (d1 <= 0.0 && d2 <= 0.0) return a;
    const Vec3 bx = x - b;
    const double d3 = dot(ab, bx), d4 = dot(ac, bx);
    if (d3 >= 0.0 && d4 <= d3) return b;
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return a + (d1 / (d1 - d3)) * ab;
    const Vec3 cx = x - c;
    const double d5 = dot(ab, cx), d6 = dot(ac, cx);
    if (d6 >= 0.0 && d5 <= d6) return c;
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return a + (d2 / (d2 - d6)) * ac;
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0) return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
    const double scale = 1.0 / (va + vb + vc);
    return a + (vb * scale) * ab + (vc * scale) * ac;
  }
  bool may_touch(const Vec3& x, double reach) const {
    const Bounds<3> box = bounds();
    return within_box(x, box.lower, box.upper, reach);
  }
  Bounds<3> bounds() const { return bounds_of<3>({a, b, c}); }
  void translate(const Vec3& d) { a += d, b += d, c += d; }
};

template <int D>
using WallShape =
    std::conditional_t<D == 2, std::variant<Segment>, std::variant<RevolvedSegment, Rectangle, Triangle>>;

template <int D>
struct WallPatch {
  std::string name;
  WallShape<D> shape;
  int surface = 0;     // patches of one surface share edges (SPEC §4)
  bool active = true;  // the gate is switched off at t_open
  bool is_gate = false;
  // A mesh's triangles joined across edges folded by less than the feature angle share a
  // smooth region (-1: none, the analytic patches): a particle touching several triangles of
  // one region that face nearly the same way touches the region once (Engine::wall_forces).
  int smooth_region = -1;
  Vec<D> plane_normal{};  // a mesh triangle's unit normal (either way round: windings vary)
  // A moving wall's velocity (a sliding gate's, a prescribed motion's): its translation plus its
  // spin about `centre`; the other walls stand still.
  Vec<D> velocity{};
  Spin<D> spin{};
  Vec<D> centre{};

  Vec<D> velocity_at(const Vec<D>& x) const { return velocity + cross(spin, x - centre); }

  Vec<D> nearest(const Vec<D>& x) const {
    return visit([&](const auto& s) { return s.nearest(x); });
  }
  bool may_touch(const Vec<D>& x, double reach) const {
    return visit([&](const auto& s) { return s.may_touch(x, reach); });
  }
  Bounds<D> bounds() const {
    return visit([&](const auto& s) { return s.bounds(); });
  }

 private:
  // std::visit, by hand: GCC called through a table for every candidate patch.
  template <class F>
  auto visit(F&& f) const {
    if constexpr (std::variant_size_v<WallShape<D>> == 1) {
      return f(*std::get_if<0>(&shape));
    } else {
      switch (shape.index()) {
        case 0: return f(*std::get_if<0>(&shape));
        case 1: return f(*std::get_if<1>(&shape));
        default: return f(*std::get_if<2>(&shape));
      }
    }
  }
};

}  // namespace hopperdem
