#pragma once
// The wall patches a particle may touch, found by its cell: a uniform grid over the walls in
// which each cell lists the patches whose bounding box, widened by `reach`, overlaps the
// cell. A particle within `reach` of a patch lies in a cell that lists it, so one cell's list
// is a superset of the patches it can touch. For containers of many patches (a mesh's
// triangles) it takes the place of a loop over all of them.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include "hopperdem/geometry/walls.hpp"

namespace hopperdem {

template <int D>
class PatchGrid {
public:
  PatchGrid() = default;
  // Cells about as wide as twice the reach, but no more than kMaxCells of them.
  PatchGrid(const std::vector<WallPatch<D>>& patches, double reach) : reach_(reach) {
    if (patches.empty()) return;
    std::vector<Bounds<D>> boxes;
    for (const auto& patch : patches) {
      Bounds<D> box = patch.bounds();
      for (int k = 0; k < D; ++k) {
        box.lower[k] -= reach;
        box.upper[k] += reach;
      }
      boxes.push_back(box);
    }
    Bounds<D> all = boxes.front();
    for (const auto& box : boxes) all.include(box);
    lower_ = all.lower;
    double volume = 1.0;
    for (int k = 0; k < D; ++k) volume *= all.upper[k] - all.lower[k];
    cell_ = std::max({2.0 * reach, std::pow(volume / kMaxCells, 1.0 / D), 1e-9});
    std::size_t cells = 1;
    for (int k = 0; k < D; ++k) {
      across_[k] = std::max(1, static_cast<int>(std::ceil((all.upper[k] - all.lower[k]) / cell_)));
      cells *= static_cast<std::size_t>(across_[k]);
    }
    // Two passes over the patches: count per cell, then fill (compressed rows).
    start_.assign(cells + 1, 0);
    for (int pass = 0; pass < 2; ++pass) {
      std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
      for (std::size_t w = 0; w < boxes.size(); ++w)
        for_cells(boxes[w], [&](std::size_t cell) {
          if (pass == 0) ++start_[cell + 1];
          else patches_[fill[cell]++] = static_cast<std::uint32_t>(w);
        });
      if (pass == 0) {
        for (std::size_t c = 0; c < cells; ++c) start_[c + 1] += start_[c];
        patches_.resize(start_.back());
      }
    }
  }

  double reach() const { return reach_; }
  bool empty() const { return start_.empty(); }
  // The patches listed in the cell of x (x outside the grid: the nearest border cell's).
  std::span<const std::uint32_t> near(const Vec<D>& x) const {
    std::size_t cell = 0;
    for (int k = D - 1; k >= 0; --k) {
      const int at = std::clamp(static_cast<int>(std::floor((x[k] - lower_[k]) / cell_)), 0, across_[k] - 1);
      cell = cell * static_cast<std::size_t>(across_[k]) + static_cast<std::size_t>(at);
    }
    return {patches_.data() + start_[cell], patches_.data() + start_[cell + 1]};
  }

private:
  static constexpr double kMaxCells = 1 << 21;

  template <class F>
  void for_cells(const Bounds<D>& box, F&& visit) const {
    std::array<int, D> first{}, last{}, at{};
    for (int k = 0; k < D; ++k) {
      first[k] = std::clamp(static_cast<int>(std::floor((box.lower[k] - lower_[k]) / cell_)), 0, across_[k] - 1);
      last[k] = std::clamp(static_cast<int>(std::floor((box.upper[k] - lower_[k]) / cell_)), 0, across_[k] - 1);
    }
    at = first;
    while (true) {
      std::size_t cell = 0;
      for (int k = D - 1; k >= 0; --k) cell = cell * static_cast<std::size_t>(across_[k]) + static_cast<std::size_t>(at[k]);
      visit(cell);
      int k = 0;
      while (k < D && at[k] == last[k]) at[k] = first[k], ++k;
      if (k == D) return;
      ++at[k];
    }
  }

  double reach_ = 0.0, cell_ = 1.0;
  Vec<D> lower_{};
  std::array<int, D> across_{};
  std::vector<std::uint32_t> start_, patches_;
};

}  // namespace hopperdem
