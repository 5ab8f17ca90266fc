#pragma once
// Small fixed-size vectors and the few facts that differ between 2D and 3D.
// One code path serves both dimensions: everything dimension-specific lives here.
#include <array>
#include <cmath>
#include <cstddef>
#include <numbers>
#include <type_traits>

namespace hopperdem {

template <int D>
struct Vec {
  std::array<double, D> c{};

  constexpr double& operator[](std::size_t k) { return c[k]; }
  constexpr double operator[](std::size_t k) const { return c[k]; }

  constexpr Vec& operator+=(const Vec& o) { for (int k = 0; k < D; ++k) c[k] += o.c[k]; return *this; }
  constexpr Vec& operator-=(const Vec& o) { for (int k = 0; k < D; ++k) c[k] -= o.c[k]; return *this; }
  constexpr Vec& operator*=(double s) { for (int k = 0; k < D; ++k) c[k] *= s; return *this; }
  friend constexpr Vec operator+(Vec a, const Vec& b) { return a += b; }
  friend constexpr Vec operator-(Vec a, const Vec& b) { return a -= b; }
  friend constexpr Vec operator*(Vec a, double s) { return a *= s; }
  friend constexpr Vec operator*(double s, Vec a) { return a *= s; }
  friend constexpr Vec operator-(Vec a) { return a *= -1.0; }
  friend constexpr bool operator==(const Vec&, const Vec&) = default;
};

template <int D>
constexpr double dot(const Vec<D>& a, const Vec<D>& b) {
  double s = 0;
  for (int k = 0; k < D; ++k) s += a[k] * b[k];
  return s;
}
template <int D>
constexpr double norm2(const Vec<D>& a) { return dot(a, a); }
template <int D>
inline double norm(const Vec<D>& a) { return std::sqrt(norm2(a)); }

using Vec2 = Vec<2>;
using Vec3 = Vec<3>;

// Angular quantities: a scalar about z in 2D, a vector in 3D.
template <int D>
using Spin = std::conditional_t<D == 2, double, Vec3>;

inline double spin_norm2(double w) { return w * w; }
inline double spin_norm2(const Vec3& w) { return norm2(w); }

// w × r for an angular quantity w and a vector r.
inline Vec2 cross(double w, const Vec2& r) { return {{-w * r[1], w * r[0]}}; }
inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return {{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}};
}
// a × b for two vectors, as an angular quantity (a torque).
inline double cross(const Vec2& a, const Vec2& b) { return a[0] * b[1] - a[1] * b[0]; }

// Mass and moment of inertia in reduced units (SPEC §1): one material density, the particle
// of diameter σ = 1 has mass 1; 2D discs are cylinders of unit thickness.
template <int D>
constexpr double particle_mass(double diameter) {
  return D == 2 ? diameter * diameter : diameter * diameter * diameter;
}
template <int D>
constexpr double moment_of_inertia(double mass, double diameter) {
  const double radius = 0.5 * diameter;
  return (D == 2 ? 0.5 : 0.4) * mass * radius * radius;  // disc ½mR², sphere ⅖mR²
}
// Nominal area (2D) or volume (3D) of a particle of diameter d.
template <int D>
constexpr double particle_measure(double diameter) {
  return D == 2 ? std::numbers::pi / 4 * diameter * diameter
                : std::numbers::pi / 6 * diameter * diameter * diameter;
}

}  // namespace hopperdem
