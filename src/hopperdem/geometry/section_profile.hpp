#pragma once
// The area of a container's horizontal cross-sections against the height, and the measure below
// a height, its integral. Exact for walls of flat triangles: between two heights of their corners
// each cross-section is a polygon whose corners move linearly with the height, so its area is
// quadratic there, held by its values at the bottom, middle and top of the stretch.
#include <algorithm>
#include <array>
#include <utility>
#include <vector>

namespace hopperdem {

class SectionProfile {
 public:
  SectionProfile() = default;
  // `heights` increasing from the region's bottom; `areas[k]` the cross-section's area at the
  // bottom, middle and top of [heights[k], heights[k + 1]] (a jump at a height is a flat face).
  SectionProfile(std::vector<double> heights, std::vector<std::array<double, 3>> areas)
      : heights_(std::move(heights)), areas_(std::move(areas)), below_(heights_.size(), 0.0) {
    for (std::size_t k = 0; k < areas_.size(); ++k)  // Simpson's rule: exact for a quadratic
      below_[k + 1] =
          below_[k] + (heights_[k + 1] - heights_[k]) / 6 * (areas_[k][0] + 4 * areas_[k][1] + areas_[k][2]);
  }

  bool empty() const { return areas_.empty(); }

  // From the bottom to h; above the top the top's cross-section goes on straight up (as the
  // analytic hopper's cylinder does above its walls).
  double measure_below(double h) const {
    if (areas_.empty() || h <= heights_.front()) return 0.0;
    if (h >= heights_.back()) return below_.back() + areas_.back()[2] * (h - heights_.back());
    const std::size_t k = std::upper_bound(heights_.begin(), heights_.end(), h) - heights_.begin() - 1;
    const double width = heights_[k + 1] - heights_[k], t = (h - heights_[k]) / width;
    const auto& [bottom, middle, top] = areas_[k];
    // The integrals over [0, t] of the quadratics that are 1 at 0, ½ or 1 and 0 at the others.
    return below_[k] + width * (bottom * t * (1 - t * (1.5 - t * 2 / 3)) + middle * t * t * (2 - t * 4 / 3) +
                                top * t * t * (t * 2 / 3 - 0.5));
  }

 private:
  std::vector<double> heights_;
  std::vector<std::array<double, 3>> areas_;
  std::vector<double> below_;  // the measure below each of heights_
};

}  // namespace hopperdem
