#pragma once
// One contact, particle–particle or particle–wall, composed in the fixed order of SPEC §3:
// geometry → elastic normal force → normal damping → no-attraction clamp → Mindlin-type
// tangential force with memory → damping → Coulomb cap. Pure functions; the tangential
// history is an explicit argument so the caller decides where it lives.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "hopperdem/contact/normal_laws.hpp"
#include "hopperdem/math/vec.hpp"

namespace hopperdem {

// Parameters of one material pair (particle–particle or particle–wall), SPEC §3.2–3.3.
struct MaterialPair {
  double friction = 0.6;            // μ (Amontons)
  double displacement_ratio = 0.73; // δ_R: δ_max = δ_R δ_n (eq. 13)
  double normal_damping = 0.5;      // c_n, fraction of critical damping (eq. 9)
  double tangential_damping = 0.5;  // c_t (eq. 11)
};

// The choices SPEC leaves open ("conventions"), each a setting; the defaults are SPEC's.
enum class DampingModel { critical_fraction, absolute };  // γ = 2c√(m_eff k) (SPEC) or γ = c
enum class DampingSlope { initial, current };   // tangential dashpot from k_T0 (SPEC) or the local slope
enum class CoulombCap { total, elastic };       // |F_t| ≤ μ F_n with damping (SPEC) or ≤ μ F_N
enum class LeverArm { diameter_ratio, radius }; // a_i = r d_i/(d_i + d_j), wall: h (SPEC); or a_i = R_i
enum class WallModel { mirror, plane };         // mirror-image particle (SPEC) or sphere/disc–plane

struct ContactConventions {
  DampingModel damping = DampingModel::critical_fraction;
  DampingSlope tangential_slope = DampingSlope::initial;
  CoulombCap coulomb_cap = CoulombCap::total;
  LeverArm lever_arm = LeverArm::diameter_ratio;
  WallModel wall = WallModel::mirror;
  bool no_attraction = true;  // F_n ← max(F_n, 0)
  bool limit_damping = true;  // γ ≤ m_eff/Δt (SPEC §3.3.6 guard)
};

// Hertz–Mindlin estimate of δ_R (paper eq. 14 / A10): δ_R = μ (2 − ν)/(2 (1 − ν)).
inline double displacement_ratio_from_hertz_mindlin(double friction, double poisson_ratio) {
  return friction * (2.0 - poisson_ratio) / (2.0 * (1.0 - poisson_ratio));
}

// Counters of the events SPEC asks to be visible.
struct ContactCounters {
  std::uint64_t contacts = 0;
  std::uint64_t sliding = 0;          // gross sliding: |δ_t| clipped to δ_max
  std::uint64_t damping_limited = 0;  // a dashpot clipped to m_eff/Δt (SPEC §3.3.6 guard)
  double largest_overlap = 0.0;       // largest geometric overlap σ_ij − r, in σ (no division per contact)
  double largest_normal_force = 0.0;  // largest elastic F_N
  double largest_tangential_force2 = 0.0;  // squared: see contact_force
  double largest_tangential_force() const { return std::sqrt(largest_tangential_force2); }

  void merge(const ContactCounters& o) {
    contacts += o.contacts;
    sliding += o.sliding;
    damping_limited += o.damping_limited;
    largest_overlap = std::max(largest_overlap, o.largest_overlap);
    largest_normal_force = std::max(largest_normal_force, o.largest_normal_force);
    largest_tangential_force2 = std::max(largest_tangential_force2, o.largest_tangential_force2);
  }
};

template <int D>
struct ContactGeometry {
  Vec<D> normal;         // unit vector from i to j (or to the wall's nearest point)
  double separation;     // r (for a wall: 2h, the mirror image, SPEC §4)
  PairShape shape;
  double cutoff;         // σ_c
  double effective_mass; // m_eff
  Vec<D> relative_velocity;  // of i w.r.t. j at the contact point (SPEC §3.3.2)
};

template <int D>
struct ContactResult {
  Vec<D> force_on_i;   // −F_n n + F_t (SPEC §3.4)
  Vec<D> tangential;   // F_t, for the torques
  double elastic_normal = 0;
};

namespace detail {
// A dashpot coefficient: a fraction of critical damping 2c√(m k) or c itself, limited to
// m/Δt, the largest an explicit step integrates stably.
inline double dashpot(double fraction, double mass, double stiffness, double dt, const ContactConventions& conventions,
                      ContactCounters& counters) {
  double gamma = conventions.damping == DampingModel::critical_fraction ? 2.0 * fraction * std::sqrt(mass * stiffness)
                                                                        : fraction;
  if (conventions.limit_damping && gamma * dt > mass) {
    gamma = mass / dt;
    ++counters.damping_limited;
  }
  return gamma;
}
}  // namespace detail

// Mindlin-type friction with memory (SPEC §3.3, eqs 10–14, 17–18). Updates δ_t in place and
// returns the tangential force on i, F_t.
template <int D>
Vec<D> mindlin_tangential_force(Vec<D>& displacement, const Vec<D>& normal, const Vec<D>& tangential_velocity,
                                double elastic_normal, double total_normal, double overlap, double effective_mass,
                                const MaterialPair& material, double dt, ContactCounters& counters,
                                const ContactConventions& conventions = {}) {
  // 3: rotate the stored δ_t onto the current tangent plane, keeping its magnitude (eq. 18).
  const double stored = norm2(displacement);
  if (stored > 0.0) {
    displacement -= dot(displacement, normal) * normal;
    const double projected = norm2(displacement);
    if (projected > 0.0) displacement *= std::sqrt(stored / projected);
  }
  displacement += tangential_velocity * dt;

  // 4: gross sliding at δ_max = δ_R δ_n (eq. 13).
  const double limit = material.displacement_ratio * overlap;
  if (limit <= 0.0 || material.friction <= 0.0) {
    if (limit <= 0.0) displacement = {};
    return {};
  }
  // The divisions are independent of one another so that they overlap (the kernel is bound by
  // the latency of its divisions and square roots).
  const double inverse_limit = 1.0 / limit;
  const double magnitude2 = norm2(displacement);
  const double magnitude = std::sqrt(magnitude2);
  const double inverse_magnitude = magnitude2 > 0.0 ? 1.0 / magnitude : 0.0;
  double used = magnitude, inverse_used = inverse_magnitude;
  if (magnitude2 > limit * limit) {
    displacement *= limit * inverse_magnitude;
    used = limit;
    inverse_used = inverse_limit;
    ++counters.sliding;
  }
  // 5: F_T = −μ F_N [1 − (1 − |δ_t|/δ_max)^{3/2}] δ_t/|δ_t| (eq. 10).
  // Clamped: at gross sliding used = limit, and a fused multiply-add (-march=native, aarch64)
  // makes 1 − limit·(1/limit) a rounding below zero, whose square root is NaN.
  const double remaining = std::max(1.0 - used * inverse_limit, 0.0);
  const double root = std::sqrt(remaining);
  Vec<D> force = displacement * (-material.friction * elastic_normal * (1.0 - remaining * root) * inverse_used);
  // 6: damping (eq. 11) with the Mindlin slope: initially k_T0 = 3 μ F_N / (2 δ_max).
  const double initial_stiffness = 1.5 * material.friction * elastic_normal * inverse_limit;
  const double stiffness =
      conventions.tangential_slope == DampingSlope::initial ? initial_stiffness : initial_stiffness * root;
  force -= tangential_velocity *
           detail::dashpot(material.tangential_damping, effective_mass, stiffness, dt, conventions, counters);
  // Coulomb cap (convention: on the total tangential force, against μ F_n).
  const double cap =
      material.friction * std::max(conventions.coulomb_cap == CoulombCap::total ? total_normal : elastic_normal, 0.0);
  const double force_magnitude2 = norm2(force);
  if (force_magnitude2 > cap * cap) force *= cap / std::sqrt(force_magnitude2);
  return force;
}

// The whole contact (SPEC §3.1–3.4). `displacement` is this contact's stored δ_t.
template <int D, class Law>
ContactResult<D> contact_force(const Law& law, const ContactGeometry<D>& g, Vec<D>& displacement,
                               const MaterialPair& material, double dt, ContactCounters& counters,
                               const ContactConventions& conventions = {}) {
  const auto [elastic, stiffness] = law.response(g.separation, g.shape);  // F_N, k_N (eqs 1–5)
  const double approach_speed = dot(g.relative_velocity, g.normal);      // v_n > 0 approaching
  const double damping =
      detail::dashpot(material.normal_damping, g.effective_mass, stiffness, dt, conventions, counters);  // eq. 9
  double total_normal = elastic + damping * approach_speed;
  if (conventions.no_attraction) total_normal = std::max(total_normal, 0.0);
  const Vec<D> tangential_velocity = g.relative_velocity - approach_speed * g.normal;
  const double overlap = g.cutoff - g.separation;  // δ_n measured from the cut-off
  const Vec<D> tangential =
      mindlin_tangential_force(displacement, g.normal, tangential_velocity, elastic, total_normal, overlap,
                               g.effective_mass, material, dt, counters, conventions);
  ++counters.contacts;
  counters.largest_overlap = std::max(counters.largest_overlap, g.shape.sigma - g.separation);
  counters.largest_normal_force = std::max(counters.largest_normal_force, elastic);
  // Squared here, rooted once per pass by the caller (no extra square root per contact).
  counters.largest_tangential_force2 = std::max(counters.largest_tangential_force2, norm2(tangential));
  return {tangential - total_normal * g.normal, tangential, elastic};
}

}  // namespace hopperdem
