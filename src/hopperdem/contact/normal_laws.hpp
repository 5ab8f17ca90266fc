#pragma once
// The elastic normal force laws of SPEC §3.1 (paper eqs 1–5). Each law is a small struct of
// parameters with pure functions of the centre separation r; the pair's reference diameter
// σ_ij and reduced radius R* come in as a PairShape. All cut-offs are a fixed multiple of
// σ_ij, which lets the neighbour list use one ratio for every pair.
// Units: force in mg, length in σ (SPEC §1).
#include <cmath>
#include <string_view>
#include <variant>

namespace hopperdem {

struct PairShape {
  double sigma;           // σ_ij = (d_i + d_j)/2 (SPEC §2)
  double reduced_radius;  // R* = R_i R_j/(R_i + R_j)
};

// Elastic force and local stiffness together: the contact needs both, and for the CI law they
// share the expensive power. A law's `response`, the one the contact uses, is its lane code in
// contact_model-inl.hpp (normal_response in contact_force.hpp for one separation); the
// closed forms here (force, stiffness, energy) are for the time-step check and the analysis.
struct NormalResponse {
  double force;      // F_N
  double stiffness;  // k_N = −dF_N/dr
};

// x^n for a non-negative integer n by repeated squaring: several times faster than std::pow
// for the paper's n + 1 = 37, 73, 145.
inline double integer_power(double x, unsigned n) {
  double result = 1.0;
  while (n) {
    if (n & 1u) result *= x;
    x *= x;
    n >>= 1u;
  }
  return result;
}

// Hertz (eq. 1): F_N = (4/3) E* √R* (σ_ij − r)^{3/2}, k_N = 2 E* √R* (σ_ij − r)^{1/2} (eq. 4).
struct HertzLaw {
  static constexpr std::string_view name = "hertz";
  double modulus = 50000.0;  // E*, reduced units

  double cutoff_ratio() const { return 1.0; }
  double force(double r, const PairShape& s) const {
    const double overlap = s.sigma - r;
    return 4.0 / 3.0 * modulus * std::sqrt(s.reduced_radius) * overlap * std::sqrt(overlap);
  }
  double stiffness(double r, const PairShape& s) const {
    return 2.0 * modulus * std::sqrt(s.reduced_radius * (s.sigma - r));
  }
  double energy(double r, const PairShape& s) const {  // ∫ F dr from r to σ_ij
    const double overlap = s.sigma - r;
    return 8.0 / 15.0 * modulus * std::sqrt(s.reduced_radius) * overlap * overlap * std::sqrt(overlap);
  }
};

// Continuous interaction (eq. 2): F_N = (σ_ij/r)^{n+1} for r < σ_c = cutoff_ratio·σ_ij,
// from φ = (σ_ij/n)(σ_ij/r)^n; k_N = (n+1) F_N / r (eq. 5).
struct ContinuousLaw {
  static constexpr std::string_view name = "ci";
  double exponent = 36.0;  // n
  double ratio = 1.2;      // σ_c/σ_ij, resolved from the cut-off mode (SPEC §3.1)

  double cutoff_ratio() const { return ratio; }
  double force(double r, const PairShape& s) const { return power_of(s.sigma / r); }
  // x^(n+1): by repeated squaring where n + 1 is an integer up to 1024, else std::pow.
  double power_of(double x) const {
    const double power = exponent + 1.0;
    const bool integral = power == std::floor(power) && power <= 1024.0;
    return integral ? integer_power(x, static_cast<unsigned>(power)) : std::pow(x, power);
  }
  double stiffness(double r, const PairShape& s) const { return (exponent + 1.0) * force(r, s) / r; }
  double energy(double r, const PairShape& s) const {  // φ(r) − φ(σ_c)
    return s.sigma / exponent * (std::pow(s.sigma / r, exponent) - std::pow(1.0 / ratio, exponent));
  }
  // σ_c/σ_ij at which F_N falls to `force_at_cutoff` (the paper's force criterion).
  static double ratio_for_cutoff_force(double exponent, double force_at_cutoff) {
    return std::pow(force_at_cutoff, -1.0 / (exponent + 1.0));
  }
};

// Hooke (eq. 3): F_N = k (σ_ij − r), k_N = k.
struct HookeLaw {
  static constexpr std::string_view name = "hooke";
  double spring = 500.0;  // k

  double cutoff_ratio() const { return 1.0; }
  double force(double r, const PairShape& s) const { return spring * (s.sigma - r); }
  double stiffness(double, const PairShape&) const { return spring; }
  double energy(double r, const PairShape& s) const {
    const double overlap = s.sigma - r;
    return 0.5 * spring * overlap * overlap;
  }
};

using NormalLaw = std::variant<HertzLaw, ContinuousLaw, HookeLaw>;

// The separation, between 0 and the cut-off, at which a quantity that falls as r grows (a
// law's force or stored energy) equals `target`; by bisection (the laws have no common inverse).
template <class Quantity>
double separation_where(Quantity quantity, double cutoff, double target) {
  double inside = 1e-3 * cutoff, outside = cutoff;
  for (int k = 0; k < 100; ++k) {
    const double mid = 0.5 * (inside + outside);
    (quantity(mid) > target ? inside : outside) = mid;
  }
  return 0.5 * (inside + outside);
}

inline double cutoff_ratio(const NormalLaw& law) {
  return std::visit([](const auto& l) { return l.cutoff_ratio(); }, law);
}

}  // namespace hopperdem
