#pragma once
// The particles' diameters (issue 13): SPEC's uniform spread δ, a discrete mixture of species
// given by number or by mass fractions, or a truncated lognormal. σ is the largest diameter:
// every size lies in (0, 1], so the contact reach and the neighbour grid sized for σ hold for
// every particle, and the time-step check takes the smallest. Each draw takes the generator's
// numbers in a fixed way, so one seed gives one bed on every machine; the uniform draw is the
// one SPEC's runs have always made.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

namespace hopperdem {

enum class SizeKind { uniform, discrete, lognormal };

struct SizeDistribution {
  SizeKind kind = SizeKind::uniform;
  double polydispersity = 0.1;            // uniform: diameters in [1 − δ, 1]
  std::vector<double> sizes;              // discrete: one diameter per species
  std::vector<double> number_fractions;   // discrete: per species, summing to 1
  double median = 0.8, spread = 1.15;     // lognormal: median diameter, geometric standard deviation
  double smallest_size = 0.5;             // lognormal: the draw is kept within [smallest_size, 1]

  struct Draw {
    double diameter;
    int species;
  };

  double smallest() const {
    switch (kind) {
      case SizeKind::uniform: return 1.0 - polydispersity;
      case SizeKind::discrete: return *std::min_element(sizes.begin(), sizes.end());
      case SizeKind::lognormal: return smallest_size;
    }
    return 1.0;
  }

  // The number-weighted mean diameter (Beverloo's d).
  double mean_diameter() const { return mean_power(1); }

  // The number-weighted mean of d^k: k = 1 the mean diameter, k = D the mean volume over σ^D's.
  double mean_power(int k) const {
    switch (kind) {
      case SizeKind::uniform:  // d uniform in [1 − δ, 1]
        return polydispersity > 0 ? (1.0 - std::pow(1.0 - polydispersity, k + 1)) / ((k + 1) * polydispersity) : 1.0;
      case SizeKind::discrete: {
        double mean = 0;
        for (std::size_t j = 0; j < sizes.size(); ++j) mean += number_fractions[j] * std::pow(sizes[j], k);
        return mean;
      }
      case SizeKind::lognormal: {  // E[d^k | a ≤ d ≤ 1] of the lognormal with μ = ln median, s = ln spread
        const double mu = std::log(median), s = std::log(spread);
        auto phi = [](double x) { return 0.5 * std::erfc(-x / std::numbers::sqrt2); };
        const double a = (std::log(smallest_size) - mu) / s, b = (0.0 - mu) / s;
        return std::pow(median, k) * std::exp(0.5 * k * k * s * s) * (phi(b - k * s) - phi(a - k * s)) /
               (phi(b) - phi(a));
      }
    }
    return 1.0;
  }

  template <class Random>
  Draw draw(Random& random) const {
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    switch (kind) {
      case SizeKind::uniform: return {1.0 - polydispersity * unit(random), 0};
      case SizeKind::discrete: {
        const double u = unit(random);
        double cumulative = 0;
        for (std::size_t k = 0; k + 1 < sizes.size(); ++k) {
          cumulative += number_fractions[k];
          if (u < cumulative) return {sizes[k], static_cast<int>(k)};
        }
        return {sizes.back(), static_cast<int>(sizes.size()) - 1};
      }
      case SizeKind::lognormal: {  // Box–Muller, drawn again until within [smallest_size, 1]
        for (int attempt = 0; attempt < 10000; ++attempt) {
          const double u1 = unit(random), u2 = unit(random);
          const double z = std::sqrt(-2.0 * std::log(1.0 - u1)) * std::cos(2.0 * std::numbers::pi * u2);
          const double d = median * std::pow(spread, z);
          if (d >= smallest_size && d <= 1.0) return {d, 0};
        }
        throw std::runtime_error("lognormal sizes: no draw within [particles.size_min, 1] in 10000 tries");
      }
    }
    return {1.0, 0};
  }
};

// Number fractions of species of diameters `sizes` from their mass fractions: a species'
// particles weigh d^D each (unit density), so n_k ∝ w_k / d_k^D, normalised.
inline std::vector<double> number_fractions_from_mass(const std::vector<double>& sizes,
                                                      const std::vector<double>& mass_fractions, int dimension) {
  std::vector<double> n(sizes.size());
  double total = 0;
  for (std::size_t k = 0; k < sizes.size(); ++k) total += n[k] = mass_fractions[k] / std::pow(sizes[k], dimension);
  for (double& x : n) x /= total;
  return n;
}

}  // namespace hopperdem
