#pragma once
// A wall's prescribed motion (issue 29): a rotation about an axis whose angular velocity is
// reached linearly over a ramp, a translation at a constant velocity, or a sinusoidal
// vibration. Where a point of the wall is and how fast it moves at time t are closed forms of
// its start and t, never sums over steps: a resumed run places the wall with the same bits.
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>
#include <variant>
#include <vector>

#include "hopperdem/geometry/walls.hpp"
#include "hopperdem/math/vec.hpp"

namespace hopperdem {

enum class MotionKind { none, rotation, translation, vibration };
inline constexpr std::array<const char*, 4> kMotionKindNames = {"none", "rotation", "translation", "vibration"};

struct WallMotion {
  MotionKind kind = MotionKind::none;
  double start = 0.0;  // the wall stands still before
  // rotation: about the line through `centre` along the unit `axis` (2D: ±z, the plane's normal)
  Vec3 centre{}, axis{{0, 0, 1}};
  double angular_velocity = 0.0;  // ω, rad per time unit, right-handed about the axis
  double ramp = 0.0;              // ω(t) = ω min(1, t/ramp) after the start
  Vec3 velocity{};                // translation
  Vec3 offset{};                  // translation: where it had got to at its start (a motion changed mid-run)
  Vec3 direction{{0, 0, 1}};      // vibration: A sin(2π f t) along this unit direction
  double amplitude = 0.0, frequency = 0.0;

  double elapsed(double t) const { return std::max(0.0, t - start); }
  // ω(t) and its integral, the angle turned.
  double spin(double t) const {
    if (t < start) return 0.0;
    const double s = elapsed(t);
    return ramp > 0.0 && s < ramp ? angular_velocity * (s / ramp) : angular_velocity;
  }
  double angle(double t) const {
    const double s = elapsed(t);
    if (!(ramp > 0.0)) return angular_velocity * s;
    return s < ramp ? angular_velocity * (s * s / (2.0 * ramp)) : angular_velocity * (s - 0.5 * ramp);
  }
  // translation and vibration: how far the wall has moved, and its velocity
  Vec3 shift(double t) const {
    const double s = elapsed(t);
    if (kind == MotionKind::translation) return s * velocity + offset;
    if (kind == MotionKind::vibration) return (amplitude * std::sin(2.0 * std::numbers::pi * frequency * s)) * direction;
    return {};
  }
  Vec3 shift_velocity(double t) const {
    if (t < start) return {};
    if (kind == MotionKind::translation) return velocity;
    if (kind == MotionKind::vibration) {
      const double w = 2.0 * std::numbers::pi * frequency;
      return (amplitude * w * std::cos(w * elapsed(t))) * direction;
    }
    return {};
  }

  // Where the wall is at time t, as the map of its start points (below).
  template <int D>
  struct Pose;
  template <int D>
  Pose<D> pose(double t) const;
  // The wall's spin about `centre` at t (2D: about +z).
  template <int D>
  Spin<D> spin_vector(double t) const {
    if (kind != MotionKind::rotation) return Spin<D>{};
    if constexpr (D == 2) return axis[2] > 0.0 ? spin(t) : -spin(t);
    else return spin(t) * axis;
  }
  // The farthest any point within `reach` of the axis (rotation), or any point at all, moves
  // between times t0 and t1.
  double travel(double t0, double t1, double reach) const {
    if (kind == MotionKind::rotation) return 2.0 * reach * std::abs(std::sin(0.5 * (angle(t1) - angle(t0))));
    return norm(shift(t1) - shift(t0));
  }

  // The first D components (a 2D run's points are (x, y)).
  template <int D>
  static Vec<D> lead(const Vec3& x) {
    Vec<D> out;
    for (int k = 0; k < D; ++k) out[k] = x[k];
    return out;
  }
};

// The motion of the wall patches of one name (a box's wall, a mesh surface's triangles).
struct NamedMotion {
  std::string wall;
  WallMotion motion;
};

// Each patch's motion, by index into `motions` (-1: none; a motion of kind none moves nothing).
// InputError for a name no patch has, a gate, a surface of revolution, a wall named twice.
template <int D>
std::vector<int> patch_motions(const std::vector<WallPatch<D>>& patches, const std::vector<NamedMotion>& motions);

// x0 → x0 + (R − I)(x0 − centre) for a rotation by θ, x0 + shift otherwise. (R − I) is zero to
// the bit at θ = 0, so a wall turned by no angle keeps its start bits.
template <int D>
struct WallMotion::Pose {
  bool turns = false;
  Vec<D> centre{}, shift{};
  Vec3 axis{};
  double sine = 0.0, versine = 0.0;  // sin θ, 1 − cos θ

  // (R − I) v. 3D: Rodrigues' formula; 2D: about the out-of-plane axis (axis[2] = ±1).
  Vec<D> change(const Vec<D>& v) const {
    if constexpr (D == 2) {
      const double s = axis[2] > 0.0 ? sine : -sine;
      return {{-s * v[1] - versine * v[0], s * v[0] - versine * v[1]}};
    } else {
      return sine * cross(axis, v) + versine * (dot(axis, v) * axis - v);
    }
  }
  Vec<D> place(const Vec<D>& x0) const { return turns ? x0 + change(x0 - centre) : x0 + shift; }
  Vec<D> orient(const Vec<D>& u0) const { return turns ? u0 + change(u0) : u0; }
};

template <int D>
WallMotion::Pose<D> WallMotion::pose(double t) const {
  Pose<D> p;
  if (kind == MotionKind::rotation) {
    const double theta = angle(t), half = std::sin(0.5 * theta);
    p.turns = true;
    p.centre = lead<D>(centre);
    p.axis = axis;
    p.sine = std::sin(theta);
    p.versine = 2.0 * half * half;  // 1 − cos θ without its cancellation
  } else {
    p.shift = lead<D>(shift(t));
  }
  return p;
}

// A wall shape that started as `start`, placed by the pose (a hopper's RevolvedSegment has no
// motion: the engine refuses one).
inline Segment placed(const Segment& start, const WallMotion::Pose<2>& p) { return {p.place(start.a), p.place(start.b)}; }
inline Rectangle placed(const Rectangle& start, const WallMotion::Pose<3>& p) {
  return {p.place(start.center), p.orient(start.u), p.orient(start.v), start.half_u, start.half_v};
}
inline Triangle placed(const Triangle& start, const WallMotion::Pose<3>& p) {
  return {p.place(start.a), p.place(start.b), p.place(start.c)};
}

}  // namespace hopperdem
