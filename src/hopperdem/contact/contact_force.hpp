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

// Hertz–Mindlin estimate of δ_R (paper eq. 14 / A10): δ_R = μ (2 − ν)/(2 (1 − ν)).
inline double displacement_ratio_from_hertz_mindlin(double friction, double poisson_ratio) {
  return friction * (2.0 - poisson_ratio) / (2.0 * (1.0 - poisson_ratio));
}

// Counters of the events SPEC asks to be visible.
struct ContactCounters {
  std::uint64_t contacts = 0;
  std::uint64_t sliding = 0;          // gross sliding: |δ_t| clipped to δ_max
  std::uint64_t damping_limited = 0;  // a dashpot clipped to m_eff/Δt (SPEC §3.3.6 guard)
  double largest_overlap = 0.0;       // largest geometric overlap (σ_ij − r)/σ_ij
  double largest_normal_force = 0.0;  // largest elastic F_N
  double largest_tangential_force = 0.0;

  void merge(const ContactCounters& o) {
    contacts += o.contacts;
    sliding += o.sliding;
    damping_limited += o.damping_limited;
    largest_overlap = std::max(largest_overlap, o.largest_overlap);
    largest_normal_force = std::max(largest_normal_force, o.largest_normal_force);
    largest_tangential_force = std::max(largest_tangential_force, o.largest_tangential_force);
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

// Mindlin-type friction with memory (SPEC §3.3, eqs 10–14, 17–18). Updates δ_t in place and
// returns the tangential force on i, F_t.
template <int D>
Vec<D> mindlin_tangential_force(Vec<D>& displacement, const Vec<D>& normal, const Vec<D>& tangential_velocity,
                                double elastic_normal, double total_normal, double overlap, double effective_mass,
                                const MaterialPair& material, double dt, ContactCounters& counters) {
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
  const double magnitude = norm(displacement);
  if (limit <= 0.0 || material.friction <= 0.0) {
    if (limit <= 0.0) displacement = {};
    return {};
  }
  double used = magnitude;
  if (magnitude > limit) {
    displacement *= limit / magnitude;
    used = limit;
    ++counters.sliding;
  }
  // 5: F_T = −μ F_N [1 − (1 − |δ_t|/δ_max)^{3/2}] δ_t/|δ_t| (eq. 10).
  Vec<D> force{};
  if (used > 0.0) {
    const double remaining = 1.0 - used / limit;
    const double mobilised = material.friction * elastic_normal * (1.0 - remaining * std::sqrt(remaining));
    force = displacement * (-mobilised / used);
  }
  // 6: damping with the initial Mindlin slope k_T0 = 3 μ F_N / (2 δ_max) (eq. 11).
  const double initial_stiffness = 1.5 * material.friction * elastic_normal / limit;
  double damping = 2.0 * material.tangential_damping * std::sqrt(effective_mass * initial_stiffness);
  if (damping > effective_mass / dt) {
    damping = effective_mass / dt;
    ++counters.damping_limited;
  }
  force -= tangential_velocity * damping;
  // Coulomb cap on the total tangential force: |F_t| ≤ μ F_n.
  const double cap = material.friction * total_normal;
  const double force_magnitude2 = norm2(force);
  if (force_magnitude2 > cap * cap) force *= cap / std::sqrt(force_magnitude2);
  return force;
}

// The whole contact (SPEC §3.1–3.4). `displacement` is this contact's stored δ_t.
template <int D, class Law>
ContactResult<D> contact_force(const Law& law, const ContactGeometry<D>& g, Vec<D>& displacement,
                               const MaterialPair& material, double dt, ContactCounters& counters) {
  const auto [elastic, stiffness] = law.response(g.separation, g.shape);  // F_N, k_N (eqs 1–5)
  const double approach_speed = dot(g.relative_velocity, g.normal);  // v_n > 0 approaching
  double damping = 2.0 * material.normal_damping * std::sqrt(g.effective_mass * stiffness);  // eq. 9
  if (damping > g.effective_mass / dt) {
    damping = g.effective_mass / dt;
    ++counters.damping_limited;
  }
  const double total_normal = std::max(elastic + damping * approach_speed, 0.0);  // never attractive
  const Vec<D> tangential_velocity = g.relative_velocity - approach_speed * g.normal;
  const double overlap = g.cutoff - g.separation;  // δ_n measured from the cut-off
  const Vec<D> tangential = mindlin_tangential_force(displacement, g.normal, tangential_velocity, elastic,
                                                     total_normal, overlap, g.effective_mass, material, dt, counters);
  ++counters.contacts;
  counters.largest_overlap = std::max(counters.largest_overlap, (g.shape.sigma - g.separation) / g.shape.sigma);
  counters.largest_normal_force = std::max(counters.largest_normal_force, elastic);
  counters.largest_tangential_force = std::max(counters.largest_tangential_force, norm(tangential));
  return {tangential - total_normal * g.normal, tangential, elastic};
}

}  // namespace hopperdem
