#pragma once
// One contact, particle–particle or particle–wall, composed in the fixed order of SPEC §3:
// geometry → elastic normal force → normal damping → no-attraction clamp → tangential force
// with memory → damping → Coulomb cap. The normal law and the tangential model are two slots
// (as LAMMPS's GranularModel composes normal, damping and tangential sub-models): each a small
// type, the loops templates on both, so a contact has no branch on either. Pure functions; the
// tangential history is an explicit argument so the caller decides where it lives.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string_view>
#include <variant>

#include "hopperdem/contact/normal_laws.hpp"
#include "hopperdem/math/vec.hpp"

namespace hopperdem {

// Parameters of one material pair (particle–particle or particle–wall), SPEC §3.2–3.3.
struct MaterialPair {
  double friction = 0.6;            // μ (Amontons)
  double displacement_ratio = 0.73; // δ_R: δ_max = δ_R δ_n (eq. 13)
  double normal_damping = 0.5;      // c_n, fraction of critical damping (eq. 9)
  double tangential_damping = 0.5;  // c_t (eq. 11)
  double tangential_stiffness = 0.0;  // k_t of the linear tangential model; 0: 2/7 of the contact's k_N
  bool operator==(const MaterialPair&) const = default;
};

// The choices SPEC leaves open ("conventions"), each a setting; the defaults are SPEC's.
// γ = 2c√(m_eff k) (SPEC), γ = c, or γ = c m_eff (LAMMPS's and LIGGGHTS's γ per unit mass)
enum class DampingModel { critical_fraction, absolute, mass_proportional };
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
  double inverse_separation;  // 1/r, as the normal was found with it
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
  double total_normal = 0;      // F_n, damped and clamped
  double normal_stiffness = 0;  // k_N
};

namespace detail {
// A dashpot coefficient: a fraction of critical damping 2c√(m k), c itself or c m, limited to
// m/Δt, the largest an explicit step integrates stably.
inline double dashpot(double fraction, double mass, double stiffness, double dt, const ContactConventions& conventions,
                      ContactCounters& counters) {
  double gamma = conventions.damping == DampingModel::critical_fraction ? 2.0 * fraction * std::sqrt(mass * stiffness)
                 : conventions.damping == DampingModel::absolute        ? fraction
                                                                        : fraction * mass;
  if (conventions.limit_damping && gamma * dt > mass) {
    gamma = mass / dt;
    ++counters.damping_limited;
  }
  return gamma;
}
// Rotates a stored δ_t onto the current tangent plane, keeping its magnitude (eq. 18).
template <int D>
[[gnu::always_inline]] inline void rotate_onto_tangent_plane(Vec<D>& displacement, const Vec<D>& normal) {
  const double stored = norm2(displacement);
  if (stored > 0.0) {
    displacement -= dot(displacement, normal) * normal;
    const double projected = norm2(displacement);
    if (projected > 0.0) displacement *= std::sqrt(stored / projected);
  }
}

// μ times the normal force the Coulomb cap is taken against (a convention).
[[gnu::always_inline]] inline double coulomb_limit(const MaterialPair& material, double elastic_normal, double total_normal,
                            const ContactConventions& conventions) {
  return material.friction *
         std::max(conventions.coulomb_cap == CoulombCap::total ? total_normal : elastic_normal, 0.0);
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
  detail::rotate_onto_tangent_plane(displacement, normal);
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
  const double cap = detail::coulomb_limit(material, elastic_normal, total_normal, conventions);
  const double force_magnitude2 = norm2(force);
  if (force_magnitude2 > cap * cap) force *= cap / std::sqrt(force_magnitude2);
  return force;
}

// The linear tangential spring with a Coulomb cap (Cundall & Strack 1979; LAMMPS
// gran/hooke/history, LIGGGHTS tangential history): F_t = −k_t δ_t − γ_t v_t, δ_t carried and
// rotated as in the Mindlin model. Where |F_t| would exceed μ F_n it is capped, and δ_t is
// reset to the displacement that gives the capped force with the same dashpot term, so the
// spring holds exactly μ F_n while sliding (as pair_gran_hooke_history does). Not SPEC's model:
// an option (contact.tangential = "linear") for cross-code comparison.
// k_t: the setting, or 2/7 of the contact's normal stiffness (LAMMPS's NULL): with it a
// sphere's tangential and normal contact periods are equal.
inline double linear_tangential_stiffness(const MaterialPair& material, double normal_stiffness) {
  return material.tangential_stiffness > 0.0 ? material.tangential_stiffness : 2.0 / 7.0 * normal_stiffness;
}

template <int D>
Vec<D> linear_tangential_force(Vec<D>& displacement, const Vec<D>& normal, const Vec<D>& tangential_velocity,
                               double elastic_normal, double total_normal, double normal_stiffness,
                               double effective_mass, const MaterialPair& material, double dt,
                               ContactCounters& counters, const ContactConventions& conventions = {}) {
  detail::rotate_onto_tangent_plane(displacement, normal);
  displacement += tangential_velocity * dt;
  const double stiffness = linear_tangential_stiffness(material, normal_stiffness);
  if (stiffness <= 0.0) {  // no spring to hold a displacement
    displacement = {};
    return {};
  }
  const double gamma =
      detail::dashpot(material.tangential_damping, effective_mass, stiffness, dt, conventions, counters);
  Vec<D> force = displacement * -stiffness - tangential_velocity * gamma;
  const double cap = detail::coulomb_limit(material, elastic_normal, total_normal, conventions);
  const double force_magnitude2 = norm2(force);
  if (force_magnitude2 > cap * cap) {
    const double scale = cap / std::sqrt(force_magnitude2);
    // −k_t δ' − γ v = scale (−k_t δ − γ v)  ⇔  δ' = scale (δ + γ v/k_t) − γ v/k_t
    const Vec<D> dashpot_displacement = tangential_velocity * (gamma / stiffness);
    displacement = scale * (displacement + dashpot_displacement) - dashpot_displacement;
    force *= scale;
    ++counters.sliding;
  }
  return force;
}

// The tangential slot. A model's `force` sees the contact after the normal force; its
// `displacement_limit` is the |δ_t| at which the contact slides, for the δ_t/δ_max records.
template <int D>
struct TangentialContact {
  Vec<D> normal;
  Vec<D> velocity;  // tangential relative velocity v_t
  double elastic_normal, total_normal, overlap, normal_stiffness, effective_mass;
};

struct MindlinTangential {  // SPEC §3.3 (the default)
  static constexpr std::string_view name = "mindlin";
  template <int D>
  Vec<D> force(Vec<D>& displacement, const TangentialContact<D>& c, const MaterialPair& material, double dt,
               ContactCounters& counters, const ContactConventions& conventions) const {
    return mindlin_tangential_force(displacement, c.normal, c.velocity, c.elastic_normal, c.total_normal, c.overlap,
                                    c.effective_mass, material, dt, counters, conventions);
  }
  double displacement_limit(const MaterialPair& material, double overlap, double, double) const {
    return material.displacement_ratio * overlap;  // δ_max = δ_R δ_n (eq. 13)
  }
};

struct LinearTangential {
  static constexpr std::string_view name = "linear";
  template <int D>
  Vec<D> force(Vec<D>& displacement, const TangentialContact<D>& c, const MaterialPair& material, double dt,
               ContactCounters& counters, const ContactConventions& conventions) const {
    return linear_tangential_force(displacement, c.normal, c.velocity, c.elastic_normal, c.total_normal,
                                   c.normal_stiffness, c.effective_mass, material, dt, counters, conventions);
  }
  double displacement_limit(const MaterialPair& material, double, double total_normal, double normal_stiffness) const {
    const double stiffness = linear_tangential_stiffness(material, normal_stiffness);
    return stiffness > 0.0 ? material.friction * std::max(total_normal, 0.0) / stiffness : 0.0;  // μ F_n / k_t
  }
};

using TangentialModel = std::variant<MindlinTangential, LinearTangential>;

// The whole contact (SPEC §3.1–3.4). `displacement` is this contact's stored δ_t.
template <int D, class Law, class Tangential>
ContactResult<D> contact_force(const Law& law, const Tangential& tangential_model, const ContactGeometry<D>& g,
                               Vec<D>& displacement,
                               const MaterialPair& material, double dt, ContactCounters& counters,
                               const ContactConventions& conventions = {}) {
  const auto [elastic, stiffness] = law.response(g.separation, g.inverse_separation, g.shape);  // F_N, k_N (eqs 1–5)
  const double approach_speed = dot(g.relative_velocity, g.normal);      // v_n > 0 approaching
  const double damping =
      detail::dashpot(material.normal_damping, g.effective_mass, stiffness, dt, conventions, counters);  // eq. 9
  double total_normal = elastic + damping * approach_speed;
  if (conventions.no_attraction) total_normal = std::max(total_normal, 0.0);
  const Vec<D> tangential_velocity = g.relative_velocity - approach_speed * g.normal;
  const double overlap = g.cutoff - g.separation;  // δ_n measured from the cut-off
  const Vec<D> tangential = tangential_model.force(
      displacement, TangentialContact<D>{g.normal, tangential_velocity, elastic, total_normal, overlap, stiffness,
                                         g.effective_mass},
      material, dt, counters, conventions);
  ++counters.contacts;
  counters.largest_overlap = std::max(counters.largest_overlap, g.shape.sigma - g.separation);
  counters.largest_normal_force = std::max(counters.largest_normal_force, elastic);
  // Squared here, rooted once per pass by the caller (no extra square root per contact).
  counters.largest_tangential_force2 = std::max(counters.largest_tangential_force2, norm2(tangential));
  return {tangential - total_normal * g.normal, tangential, elastic, total_normal, stiffness};
}

}  // namespace hopperdem
