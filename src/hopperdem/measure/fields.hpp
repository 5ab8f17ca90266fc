#pragma once
// Read-only measurements of a snapshot (SPEC §6): the free surface, bulk density, packing in a
// region (nominal, overlap-corrected, geometrically covered), coordination, and horizontal
// slices with their contact loads (Fig. 11).
#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <random>
#include <vector>

#include "hopperdem/geometry/container.hpp"
#include "hopperdem/measure/theory.hpp"
#include "hopperdem/sim/simulation.hpp"

namespace hopperdem {

// A cylinder (3D) or strip (2D) about the vertical axis: lateral distance ≤ lateral_max,
// height in [bottom, top].
struct Region {
  double lateral_max, bottom, top;
  template <int D>
  bool contains(const Vec<D>& x) const {
    double lateral2 = 0;
    for (int k = 0; k < D - 1; ++k) lateral2 += x[k] * x[k];
    return lateral2 <= lateral_max * lateral_max && x[D - 1] >= bottom && x[D - 1] <= top;
  }
  double measure(int dimension) const {
    return (top - bottom) * (dimension == 2 ? 2.0 * lateral_max : std::numbers::pi * lateral_max * lateral_max);
  }
};

template <int D>
double lateral_distance(const Vec<D>& x) {
  double lateral2 = 0;
  for (int k = 0; k < D - 1; ++k) lateral2 += x[k] * x[k];
  return std::sqrt(lateral2);
}

// Container volume (3D) or area (2D) below height h: the hopper's and the box's by formula, a
// mesh's from its triangles (built with it).
template <int D>
double container_measure_below(const Container<D>& c, double h) {
  if (c.kind == ContainerKind::mesh) return c.sections.measure_below(h);
  if (c.kind == ContainerKind::box) return (D == 2 ? c.box.width : c.box.width * c.box.depth) * std::max(h, 0.0);
  const double transition = c.transition_height();
  const double low = std::clamp(h, 0.0, transition), high = std::max(h - transition, 0.0);
  const double r0 = c.half_width_at(0.0), r1 = c.half_width_at(low), rd = 0.5 * c.geometry.diameter;
  if constexpr (D == 2) return low * (r0 + r1) + high * 2.0 * rd;
  else return std::numbers::pi * (low / 3.0 * (r0 * r0 + r0 * r1 + r1 * r1) + high * rd * rd);
}

// Height of the free surface: the mean, over lateral bins of one σ away from the walls, of
// the top of the highest particle in the bin.
template <int D>
double free_surface_height(const Particles<D>& p, const Container<D>& c) {
  std::map<std::pair<int, int>, double> highest;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec<D>& x = p.position[i];
    if (x[D - 1] < 0 || p.discharged[i]) continue;
    if (lateral_distance(x) > c.half_width_at(x[D - 1]) - 1.0) continue;
    const std::pair<int, int> bin{static_cast<int>(std::floor(x[0])), D == 3 ? static_cast<int>(std::floor(x[1])) : 0};
    auto [it, fresh] = highest.emplace(bin, x[D - 1] + 0.5 * p.diameter[i]);
    if (!fresh) it->second = std::max(it->second, x[D - 1] + 0.5 * p.diameter[i]);
  }
  if (highest.empty()) return 0.0;
  double sum = 0;
  for (const auto& entry : highest) sum += entry.second;
  return sum / highest.size();
}

struct PackingMeasures {
  double nominal = 0;            // Σ nominal particle measure (centres inside) / region measure
  double overlap_corrected = 0;  // nominal × (r̄/σ)^D, r̄ where the law gives the mean load
  double covered = 0;            // geometric fraction covered, overlaps counted once
  double mean_normal_load = 0;   // mean F_N over pair contacts in the region
  double coordination = 0;       // contacts per particle (pair ×2 + wall) in the region
  std::size_t particles = 0, contacts = 0;
};

// Separation at which the law gives `load` for a pair of unit particles (σ_ij = 1).
inline double separation_at_load(const NormalLaw& law, double load) {
  return std::visit(
      [&](const auto& l) {
        const PairShape shape{1.0, 0.25};
        return separation_where([&](double r) { return l.force(r, shape); }, l.cutoff_ratio(), load);
      },
      law);
}

template <int D>
PackingMeasures packing_in_region(const Particles<D>& p, const std::vector<ContactRecord<D>>& records,
                                  const NormalLaw& law, const Region& region, std::uint64_t seed = 1,
                                  int samples = 20000) {
  PackingMeasures m;
  double volume = 0;
  std::vector<std::size_t> nearby;  // particles that can cover a point of the region
  const Region grown{region.lateral_max + 0.5, region.bottom - 0.5, region.top + 0.5};
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.discharged[i]) continue;
    if (region.contains(p.position[i])) {
      volume += particle_measure<D>(p.diameter[i]);
      ++m.particles;
    }
    if (grown.contains(p.position[i])) nearby.push_back(i);
  }
  const double region_measure = region.measure(D);
  m.nominal = volume / region_measure;

  double load = 0;
  std::size_t pair_contacts = 0, wall_contacts = 0;
  for (const auto& r : records) {
    if (!region.contains(r.point)) continue;
    if (r.wall) {
      ++wall_contacts;
    } else {
      ++pair_contacts;
      load += r.elastic_normal;
    }
  }
  m.contacts = pair_contacts + wall_contacts;
  if (pair_contacts) m.mean_normal_load = load / pair_contacts;
  if (m.particles) m.coordination = (2.0 * pair_contacts + wall_contacts) / m.particles;
  const double ratio = pair_contacts ? separation_at_load(law, m.mean_normal_load) : 1.0;
  m.overlap_corrected = theory::overlap_corrected_fraction(D, m.nominal, ratio);

  // Covered fraction by sampling points uniformly in the region.
  std::mt19937_64 random(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int covered = 0;
  for (int n = 0; n < samples; ++n) {
    Vec<D> x{};
    if constexpr (D == 2) {
      x[0] = region.lateral_max * (2 * unit(random) - 1);
    } else {
      const double radius = region.lateral_max * std::sqrt(unit(random)), angle = 2 * std::numbers::pi * unit(random);
      x[0] = radius * std::cos(angle);
      x[1] = radius * std::sin(angle);
    }
    x[D - 1] = region.bottom + (region.top - region.bottom) * unit(random);
    covered += std::any_of(nearby.begin(), nearby.end(), [&](std::size_t i) {
      return norm2(p.position[i] - x) <= 0.25 * p.diameter[i] * p.diameter[i];
    });
  }
  m.covered = static_cast<double>(covered) / samples;
  return m;
}

struct Slice {
  double height_low, height_high;
  std::size_t particles = 0, contacts = 0;
  double solid_fraction = 0, coordination = 0, mean_normal_load = 0, max_normal_load = 0;
};

// Horizontal slices of the bed from the outlet plane to the highest particle.
template <int D>
std::vector<Slice> horizontal_slices(const Particles<D>& p, const std::vector<ContactRecord<D>>& records,
                                     const Container<D>& c, double thickness) {
  double top = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!p.discharged[i]) top = std::max(top, p.position[i][D - 1]);
  const int count = std::max(1, static_cast<int>(std::ceil(top / thickness)));
  std::vector<Slice> slices(count);
  std::vector<double> volume(count, 0.0), load(count, 0.0);
  std::vector<std::size_t> pair_contacts(count, 0), wall_contacts(count, 0);
  auto index = [&](double h) { return std::clamp(static_cast<int>(std::floor(h / thickness)), 0, count - 1); };
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.discharged[i] || p.position[i][D - 1] < 0) continue;
    const int k = index(p.position[i][D - 1]);
    ++slices[k].particles;
    volume[k] += particle_measure<D>(p.diameter[i]);
  }
  for (const auto& r : records) {
    if (r.point[D - 1] < 0) continue;
    const int k = index(r.point[D - 1]);
    ++slices[k].contacts;
    if (r.wall) {
      ++wall_contacts[k];
      continue;
    }
    ++pair_contacts[k];
    load[k] += r.elastic_normal;
    slices[k].max_normal_load = std::max(slices[k].max_normal_load, r.elastic_normal);
  }
  for (int k = 0; k < count; ++k) {
    Slice& s = slices[k];
    s.height_low = k * thickness;
    s.height_high = (k + 1) * thickness;
    const double measure = container_measure_below(c, s.height_high) - container_measure_below(c, s.height_low);
    if (measure > 0) s.solid_fraction = volume[k] / measure;
    if (s.particles) s.coordination = (2.0 * pair_contacts[k] + wall_contacts[k]) / s.particles;
    if (pair_contacts[k]) s.mean_normal_load = load[k] / pair_contacts[k];
  }
  return slices;
}

}  // namespace hopperdem
