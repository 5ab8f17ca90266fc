// The region inside a mesh container's walls, from their triangles: which side of each triangle
// it lies on, and its horizontal cross-sections above the outlet plane (granular_sections).
#include <algorithm>
#include <cmath>
#include <map>
#include <utility>
#include <variant>

#include "hopperdem/geometry/mesh.hpp"

namespace hopperdem {

namespace {

Vec3 winding_normal(const Triangle& t) { return cross(t.b - t.a, t.c - t.a); }

// For each triangle +1 or -1, times its winding's normal: the same way round as its neighbours
// across every edge it shares with exactly one other triangle (two triangles turned alike run
// through their common edge in opposite directions); and the connected piece of surface it
// belongs to, numbered.
struct ConsistentTurns {
  std::vector<int> turn, piece;
  int pieces = 0;
};

ConsistentTurns turn_consistently(const std::vector<Triangle>& triangles) {
  // Corners welded by position (to 1e-9 σ, as the built-in shapes' corners are), so that
  // surfaces given apart join where they share corners.
  std::map<std::array<long long, 3>, std::uint32_t> corner_index;
  auto corner = [&](const Vec3& x) {
    std::array<long long, 3> key;
    for (int k = 0; k < 3; ++k) key[k] = std::llround(x[k] * 1e9);
    return corner_index.try_emplace(key, static_cast<std::uint32_t>(corner_index.size())).first->second;
  };
  struct Use {
    int triangle;
    bool forward;  // runs from its lower corner index to its higher
  };
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::vector<Use>> edges;
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    const std::uint32_t c[3] = {corner(triangles[t].a), corner(triangles[t].b), corner(triangles[t].c)};
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t from = c[k], to = c[(k + 1) % 3];
      edges[{std::min(from, to), std::max(from, to)}].push_back({static_cast<int>(t), from < to});
    }
  }
  struct Neighbour {
    int triangle;
    bool same_direction;  // through the common edge: then one of the two must turn over
  };
  std::vector<std::vector<Neighbour>> neighbours(triangles.size());
  for (const auto& [ends, uses] : edges)
    if (uses.size() == 2) {  // an edge of three or more says nothing of their sides
      const bool same = uses[0].forward == uses[1].forward;
      neighbours[uses[0].triangle].push_back({uses[1].triangle, same});
      neighbours[uses[1].triangle].push_back({uses[0].triangle, same});
    }
  ConsistentTurns result{std::vector<int>(triangles.size(), 0), std::vector<int>(triangles.size(), -1)};
  std::vector<int> queue;
  for (std::size_t seed = 0; seed < triangles.size(); ++seed) {
    if (result.piece[seed] >= 0) continue;
    result.piece[seed] = result.pieces;
    result.turn[seed] = 1;
    queue.assign(1, static_cast<int>(seed));
    while (!queue.empty()) {
      const int t = queue.back();
      queue.pop_back();
      for (const Neighbour& n : neighbours[t]) {
        if (result.piece[n.triangle] >= 0) continue;
        result.piece[n.triangle] = result.pieces;
        result.turn[n.triangle] = n.same_direction ? -result.turn[t] : result.turn[t];
        queue.push_back(n.triangle);
      }
    }
    ++result.pieces;
  }
  return result;
}

// Which way the triangle faces, turned by `turn` (±1) from its winding: +1 if its normal points
// away from the region inside the walls (just beside it the point behind it is inside and the
// point in front is not), -1 if towards it, 0 if the probe cannot tell (inside on both sides or
// neither, as beside a plate outside the walls).
int facing(const Container<3>& container, const Triangle& t, int turn) {
  const Vec3 normal = winding_normal(t);
  const double offset = 1e-3 * std::sqrt(0.5 * norm(normal));  // far below the triangle's size
  const Vec3 centre = (1.0 / 3.0) * (t.a + t.b + t.c), step = (turn * offset / norm(normal)) * normal;
  const SlabWalls walls(container, centre[2] - offset, centre[2] + offset, 0.0);
  const bool behind = walls.admits(centre - step, 0.0), in_front = walls.admits(centre + step, 0.0);
  return behind == in_front ? 0 : behind ? 1 : -1;
}

// The point of edge u → w at height z (u and w at different heights).
Vec3 along(const Vec3& u, const Vec3& w, double z) { return u + ((z - u[2]) / (w[2] - u[2])) * (w - u); }

}  // namespace

SectionProfile granular_sections(const Container<3>& container) {
  std::vector<Triangle> walls;
  for (const WallPatch<3>& patch : container.patches)
    if (const auto* t = std::get_if<Triangle>(&patch.shape); t && !patch.is_gate) walls.push_back(*t);
  const ConsistentTurns turns = turn_consistently(walls);

  // Each piece's way round from probes beside its largest triangles that rise above the outlet
  // plane (a piece with none adds nothing): the majority of those that can tell.
  constexpr std::size_t kProbes = 7;
  std::vector<std::vector<int>> candidates(turns.pieces);
  for (std::size_t t = 0; t < walls.size(); ++t) {
    const Bounds<3> box = walls[t].bounds();
    if (box.upper[2] > 0.0 && box.upper[2] > box.lower[2]) candidates[turns.piece[t]].push_back(static_cast<int>(t));
  }
  std::vector<int> piece_turn(turns.pieces, 0);
  for (int piece = 0; piece < turns.pieces; ++piece) {
    std::vector<int>& probes = candidates[piece];
    const std::size_t count = std::min(kProbes, probes.size());
    std::partial_sort(probes.begin(), probes.begin() + count, probes.end(),
                      [&](int i, int j) { return norm2(winding_normal(walls[i])) > norm2(winding_normal(walls[j])); });
    int votes = 0;
    for (std::size_t k = 0; k < count; ++k) votes += facing(container, walls[probes[k]], turns.turn[probes[k]]);
    piece_turn[piece] = votes > 0 ? 1 : votes < 0 ? -1 : 0;
  }

  // The breakpoints: the outlet plane and every corner above it.
  std::vector<double> heights = {0.0};
  for (const Triangle& t : walls)
    for (const Vec3& x : {t.a, t.b, t.c})
      if (x[2] > 0.0) heights.push_back(x[2]);
  std::sort(heights.begin(), heights.end());
  heights.erase(std::unique(heights.begin(), heights.end()), heights.end());
  if (heights.size() < 2) return {};

  // Each sloping triangle's cut at height z runs from the edge across all its heights (corners
  // sorted by height: v0 → v2) to one of the others (v0 → v1 below v1, v1 → v2 above), so its
  // share of the area, (p × q)_z / 2, is a quadratic in z on each stretch between breakpoints.
  std::vector<std::array<double, 3>> areas(heights.size() - 1, {0.0, 0.0, 0.0});
  for (std::size_t t = 0; t < walls.size(); ++t) {
    const int turn = piece_turn[turns.piece[t]] * turns.turn[t];
    std::array<Vec3, 3> v = {walls[t].a, walls[t].b, walls[t].c};
    std::sort(v.begin(), v.end(), [](const Vec3& x, const Vec3& y) { return x[2] < y[2]; });
    if (turn == 0 || v[0][2] == v[2][2] || v[2][2] <= 0.0) continue;  // flat faces cut no area
    // With the region on its left the cut runs along z × n, n the normal away from the region.
    const Vec3 outward = turn * winding_normal(walls[t]), cut = v[1] - along(v[0], v[2], v[1][2]);
    const double left = outward[0] * cut[1] - outward[1] * cut[0] > 0.0 ? 0.5 : -0.5;
    auto area_at = [&](double z, bool below_middle) {
      const Vec3 p = along(v[0], v[2], z), q = below_middle ? along(v[0], v[1], z) : along(v[1], v[2], z);
      return left * (p[0] * q[1] - p[1] * q[0]);
    };
    const auto first = std::lower_bound(heights.begin(), heights.end(), std::max(v[0][2], 0.0)) - heights.begin();
    for (auto k = static_cast<std::size_t>(first); k + 1 < heights.size() && heights[k + 1] <= v[2][2]; ++k) {
      const double low = heights[k], high = heights[k + 1];
      const bool below_middle = high <= v[1][2];
      areas[k][0] += area_at(low, below_middle);
      areas[k][1] += area_at(0.5 * (low + high), below_middle);
      areas[k][2] += area_at(high, below_middle);
    }
  }
  return {std::move(heights), std::move(areas)};
}

}  // namespace hopperdem
