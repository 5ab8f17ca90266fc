#pragma once
// Size segregation of a mixture (issue 13), the fines being the species of the smallest size:
// - in discharge, the classic segregation curve: the fines' share of the mass in each tenth of
//   the discharge over their share of all the mass inserted, against the mass discharged over
//   the mass inserted, and its index, the root mean square of that ratio less one (0: the
//   discharge keeps the mixture's composition throughout);
// - in the bed at t_open (the filling's segregation): the fines' mass share near the axis and
//   near the wall (inside and outside half the radius or half-width) and in the lower and upper
//   half of the bed, each over the bed's own.
// Beside the index, the index of the same particles discharged in random orders: sampling's
// own scatter, below which the bins show no segregation.
#include <algorithm>
#include <cmath>
#include <random>
#include <nlohmann/json.hpp>
#include <vector>

#include "hopperdem/math/vec.hpp"
#include "hopperdem/particles/particles.hpp"
#include "hopperdem/particles/sizes.hpp"
#include "hopperdem/sim/simulation.hpp"

namespace hopperdem {

inline int fines_species(const SizeDistribution& sizes) {
  int fines = 0;
  for (std::size_t k = 1; k < sizes.sizes.size(); ++k)
    if (sizes.sizes[k] < sizes.sizes[fines]) fines = static_cast<int>(k);
  return fines;
}

inline bool is_mixture(const SizeDistribution& sizes) {
  return sizes.kind == SizeKind::discrete && sizes.sizes.size() >= 2;
}

// The "segregation" block's discharge part; `inserted` counts each species' particles.
template <int D>
nlohmann::ordered_json discharge_segregation(const std::vector<DischargeEvent>& events, const SizeDistribution& sizes,
                                             const std::vector<std::uint64_t>& inserted, int bins = 10) {
  const int fines = fines_species(sizes);
  double total = 0, fines_total = 0;
  for (std::size_t k = 0; k < inserted.size() && k < sizes.sizes.size(); ++k) {
    const double mass = static_cast<double>(inserted[k]) * particle_mass<D>(sizes.sizes[k]);
    total += mass;
    if (static_cast<int>(k) == fines) fines_total += mass;
  }
  nlohmann::ordered_json out = {{"fines_species", fines},
                                {"fines_diameter", sizes.sizes[fines]},
                                {"fines_mass_fraction", total > 0 ? fines_total / total : 0.0}};
  double discharged = 0;
  for (const DischargeEvent& e : events) discharged += e.mass;
  if (events.empty() || fines_total <= 0) return out;
  const double share = fines_total / total, bin_mass = discharged / bins;
  // The fines' share of each bin of the events in this order, over the mixture's.
  auto ratios = [&](const std::vector<DischargeEvent>& order) {
    std::vector<double> mass(bins, 0.0), fines_mass(bins, 0.0);
    double so_far = 0;
    for (const DischargeEvent& e : order) {
      const int bin = std::min(bins - 1, static_cast<int>(so_far / bin_mass));
      mass[bin] += e.mass;
      if (e.species == fines) fines_mass[bin] += e.mass;
      so_far += e.mass;
    }
    std::vector<std::pair<double, double>> curve;  // (bin mass, ratio)
    for (int b = 0; b < bins; ++b) curve.emplace_back(mass[b], mass[b] > 0 ? fines_mass[b] / mass[b] / share : 1.0);
    return curve;
  };
  auto index = [&](const std::vector<std::pair<double, double>>& curve) {
    double square = 0;
    for (const auto& [mass, ratio] : curve) square += (ratio - 1) * (ratio - 1);
    return std::sqrt(square / bins);
  };
  const auto curve = ratios(events);
  double done = 0;
  nlohmann::ordered_json points = nlohmann::ordered_json::array();
  for (const auto& [mass, ratio] : curve) {
    points.push_back({{"discharged_fraction", (done + 0.5 * mass) / total}, {"fines_ratio", ratio}});
    done += mass;
  }
  out["curve"] = points;
  out["index"] = index(curve);
  // What sampling alone gives: the index of the same particles in random orders (the mean of
  // 20 shuffles). An index near it is no segregation the bins can tell.
  std::vector<DischargeEvent> shuffled = events;
  std::mt19937_64 random(1);
  double noise = 0;
  for (int k = 0; k < 20; ++k) {
    std::shuffle(shuffled.begin(), shuffled.end(), random);
    noise += index(ratios(shuffled)) / 20;
  }
  out["index_of_random_order"] = noise;
  out["discharged_fraction"] = discharged / total;
  return out;
}

// The "segregation" block's static-bed part, from the bed at t_open (height `surface` its top,
// `half_width` the hopper's inner radius or half-width).
template <int D>
nlohmann::ordered_json bed_segregation(const Particles<D>& p, const SizeDistribution& sizes, double surface,
                                       double half_width) {
  const int fines = fines_species(sizes);
  // mass and fines mass: all, near the axis, near the wall, lower half, upper half
  double mass[5] = {0, 0, 0, 0, 0}, fines_mass[5] = {0, 0, 0, 0, 0};
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec<D>& x = p.position[i];
    if (p.discharged[i] || x[D - 1] < 0) continue;
    double lateral2 = 0;
    for (int k = 0; k < D - 1; ++k) lateral2 += x[k] * x[k];
    const bool inner = lateral2 < 0.25 * half_width * half_width, lower = x[D - 1] < 0.5 * surface;
    for (const int part : {0, inner ? 1 : 2, lower ? 3 : 4}) {
      mass[part] += p.mass[i];
      if (p.species[i] == fines) fines_mass[part] += p.mass[i];
    }
  }
  auto relative = [&](int part) {
    return mass[part] > 0 && fines_mass[0] > 0 ? fines_mass[part] / mass[part] / (fines_mass[0] / mass[0]) : 1.0;
  };
  return {{"fines_mass_fraction", mass[0] > 0 ? fines_mass[0] / mass[0] : 0.0},
          {"near_axis", relative(1)},
          {"near_wall", relative(2)},
          {"lower_half", relative(3)},
          {"upper_half", relative(4)},
          {"note", "the fines' mass share in each part over the bed's (1: no segregation); near the axis: within half "
                   "the radius (half-width)"}};
}

}  // namespace hopperdem
