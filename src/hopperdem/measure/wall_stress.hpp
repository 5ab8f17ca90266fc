#pragma once
// Wall stress (SPEC §6): every wall patch except the gate is cut into elements along its
// generating line (2D: the segment; 3D: the meridian of the surface of revolution, so bands;
// box walls: along their height); the contact forces on each element are summed over the
// steps of a time window and divided by the number of steps and the element's area.
// Normal stress is positive in compression; tangential stress is the component along the
// wall's generating line, positive when the material pulls the wall down (or, on a flat
// base, towards the axis). A mesh's triangles are an element each, their tangential
// direction straight down their plane. Beside the elements, the mean total force on each
// surface (a mesh container's surfaces: the load on an insert; the gate's while it is shut).
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "hopperdem/geometry/container.hpp"
#include "hopperdem/sim/simulation.hpp"

namespace hopperdem {

template <int D>
class WallStress {
public:
  struct Element {
    int patch;
    std::string patch_name;
    int index;
    double height_low, height_high;  // vertical extent
    double area;                     // 3D: σ²; 2D: σ (unit thickness)
    double normal_sum = 0, tangential_sum = 0;
    std::uint64_t contacts = 0;
  };

  WallStress(const Container<D>& container, double element_size) {
    // The forces are summed per surface: a mesh's surface (its triangles together), or each
    // patch of an analytic container, which are all one surface (gate, cone, cylinder).
    for (const auto& patch : container.patches) {
      const auto s = static_cast<std::size_t>(patch.surface);
      if (s >= triangle_surface_names_.size()) triangle_surface_names_.resize(s + 1);
      if (triangle_surface_names_[s].empty()) triangle_surface_names_[s] = patch.is_gate ? "gate" : patch.name;
    }
    for (const auto& patch : container.patches) {
      bool triangle = false;
      if constexpr (D == 3) triangle = std::holds_alternative<Triangle>(patch.shape);
      const std::string name = triangle ? triangle_surface_names_[patch.surface] : patch.name;
      const auto found = std::find(surface_names_.begin(), surface_names_.end(), name);
      patch_surface_.push_back(static_cast<int>(found - surface_names_.begin()));
      if (found == surface_names_.end()) surface_names_.push_back(name);
    }
    surface_sums_.resize(surface_names_.size());
    frames_.resize(container.patches.size());  // the gate keeps count = 0: not measured
    std::vector<int> triangles_of_surface(triangle_surface_names_.size(), 0);
    for (std::size_t p = 0; p < container.patches.size(); ++p) {
      const WallPatch<D>& patch = container.patches[p];
      if (patch.is_gate) continue;
      if constexpr (D == 3)
        if (const auto* t = std::get_if<Triangle>(&patch.shape)) {  // a mesh's: one element each
          frames_[p] = triangle_frame(*t, patch.plane_normal, static_cast<int>(elements_.size()));
          const Bounds<3> box = t->bounds();
          elements_.push_back({static_cast<int>(p), triangle_surface_names_[patch.surface], triangles_of_surface[patch.surface]++,
                               box.lower[2], box.upper[2], 0.5 * norm(cross(t->b - t->a, t->c - t->a))});
          continue;
        }
      Frame frame = frame_of(patch);
      frame.first = static_cast<int>(elements_.size());
      frame.count = std::max(1, static_cast<int>(std::round(frame.length / element_size)));
      const double ds = frame.length / frame.count;
      for (int e = 0; e < frame.count; ++e) {
        const Vec2 low = frame.start + (e * ds / frame.length) * (frame.end - frame.start);
        const Vec2 high = frame.start + ((e + 1) * ds / frame.length) * (frame.end - frame.start);
        double area = ds;  // 2D segment: force per unit length
        if constexpr (D == 3) area = frame.revolved ? std::numbers::pi * (low[0] + high[0]) * ds : frame.width * ds;
        elements_.push_back({static_cast<int>(p), patch.name, e, std::min(low[1], high[1]), std::max(low[1], high[1]),
                             area});
      }
      frames_[p] = frame;
    }
  }

  // Adds one step's contacts (the wall ones are used).
  void add(const std::vector<ContactRecord<D>>& records) {
    ++steps_;
    for (const auto& r : records) {
      if (r.wall && r.b < patch_surface_.size()) surface_sums_[patch_surface_[r.b]] -= r.force_on_a;
      if (!r.wall || r.b >= frames_.size() || frames_[r.b].count == 0) continue;
      const Frame& f = frames_[r.b];
      const auto [s, tangent] = f.length > 0 ? locate(f, r.point) : std::pair{0.0, f.slope};
      const int e = f.length > 0 ? std::min(f.count - 1, static_cast<int>(s / (f.length / f.count))) : 0;
      Element& element = elements_[f.first + e];
      const Vec<D> on_wall = -r.force_on_a;
      element.normal_sum += dot(on_wall, r.normal);
      element.tangential_sum += dot(on_wall, tangent);
      ++element.contacts;
    }
  }

  std::uint64_t steps() const { return steps_; }

  // The accumulated sums (the elements themselves follow from the container).
  template <class Archive>
  void transfer(Archive& archive) {
    std::vector<double> sums;
    if constexpr (!Archive::loading)
      for (const Element& e : elements_) sums.insert(sums.end(), {e.normal_sum, e.tangential_sum});
    archive(sums);
    archive(steps_);
    const std::size_t surfaces = surface_sums_.size();
    archive(surface_sums_);
    if constexpr (Archive::loading)
      if (surface_sums_.size() != surfaces) archive.fail("surface forces for another wall");
    if constexpr (Archive::loading) {
      if (sums.size() != 2 * elements_.size()) archive.fail("wall-stress sums for another wall");
      for (std::size_t k = 0; k < elements_.size(); ++k) {
        elements_[k].normal_sum = sums[2 * k];
        elements_[k].tangential_sum = sums[2 * k + 1];
      }
    }
  }
  const std::vector<Element>& elements() const { return elements_; }
  // The surfaces by number (a hopper's or box's walls are one surface), and the mean force
  // the particles put on each over the window's steps.
  const std::vector<std::string>& surface_names() const { return surface_names_; }
  Vec<D> surface_force(std::size_t s) const { return steps_ ? (1.0 / static_cast<double>(steps_)) * surface_sums_[s] : Vec<D>{}; }
  double normal_stress(const Element& e) const { return steps_ ? e.normal_sum / (steps_ * e.area) : 0.0; }
  double tangential_stress(const Element& e) const { return steps_ ? e.tangential_sum / (steps_ * e.area) : 0.0; }

private:
  // The generating line in the (lateral, height) plane, oriented downwards (or inwards when
  // horizontal): start is its upper (outer) end.
  struct Frame {
    Vec2 start{}, end{};
    double length = 0;
    bool revolved = false;
    double width = 0;        // 3D rectangle: extent across the generating line
    Vec<D> rect_origin{}, rect_axis{};  // 3D rectangle: start point and unit direction
    Vec<D> slope{};  // a triangle (length 0, one element): its downward direction in its plane
    int first = 0, count = 0;
  };

  // A triangle's one element; its tangential direction straight down its plane, or on a
  // horizontal triangle towards the axis.
  static Frame triangle_frame(const Triangle& t, const Vec3& normal, int element) {
    Frame f;
    f.first = element;
    f.count = 1;
    Vec3 down = Vec3{{0, 0, -1}} + normal[2] * normal;
    if (norm(down) < 1e-9) {
      const Vec3 centre = (1.0 / 3.0) * (t.a + t.b + t.c);
      down = Vec3{{-centre[0], -centre[1], 0.0}};
      if (norm(down) < 1e-9) down = Vec3{{1.0, 0.0, 0.0}};
    }
    f.slope = (1.0 / norm(down)) * down;
    return f;
  }

  static Frame orient(Frame f) {
    const Vec2 d = f.end - f.start;
    const bool upward = d[1] > 0 || (d[1] == 0 && std::abs(f.end[0]) > std::abs(f.start[0]));
    if (upward) std::swap(f.start, f.end);
    f.length = norm(f.end - f.start);
    return f;
  }

  static Frame frame_of(const WallPatch<D>& patch) {
    Frame f;
    if constexpr (D == 2) {
      const Segment& s = std::get<Segment>(patch.shape);
      f.start = s.a;
      f.end = s.b;
      return orient(f);
    } else {
      if (const auto* r = std::get_if<RevolvedSegment>(&patch.shape)) {
        f.start = {{r->rho0, r->z0}};
        f.end = {{r->rho1, r->z1}};
        f.revolved = true;
        return orient(f);
      }
      const Rectangle& rect = std::get<Rectangle>(patch.shape);
      const Vec3 a = rect.center - rect.half_v * rect.v, b = rect.center + rect.half_v * rect.v;
      const bool upward = b[2] > a[2];
      f.rect_origin = upward ? b : a;
      f.rect_axis = upward ? -rect.v : rect.v;
      f.start = {{0, f.rect_origin[2]}};
      f.end = {{0, (upward ? a : b)[2]}};
      f.length = 2 * rect.half_v;
      f.width = 2 * rect.half_u;
      return f;
    }
  }

  // Arc position along the frame and the unit tangent (downwards) at a contact point.
  static std::pair<double, Vec<D>> locate(const Frame& f, const Vec<D>& point) {
    if constexpr (D == 2) {
      const Vec2 axis = (f.end - f.start) * (1.0 / f.length);
      return {std::clamp(dot(point - f.start, axis), 0.0, f.length), axis};
    } else {
      if (!f.revolved) return {std::clamp(dot(point - f.rect_origin, f.rect_axis), 0.0, f.length), f.rect_axis};
      const double rho = std::hypot(point[0], point[1]);
      const Vec2 axis = (f.end - f.start) * (1.0 / f.length);
      const double s = std::clamp(dot(Vec2{{rho, point[2]}} - f.start, axis), 0.0, f.length);
      const double c = rho > 0 ? point[0] / rho : 1.0, sn = rho > 0 ? point[1] / rho : 0.0;
      return {s, Vec3{{axis[0] * c, axis[0] * sn, axis[1]}}};
    }
  }

  std::vector<Frame> frames_;
  std::vector<Element> elements_;
  std::vector<int> patch_surface_;  // by patch: its index in surface_names_
  std::vector<std::string> surface_names_;
  std::vector<std::string> triangle_surface_names_;  // by Patch::surface
  std::vector<Vec<D>> surface_sums_;
  std::uint64_t steps_ = 0;
};

}  // namespace hopperdem
