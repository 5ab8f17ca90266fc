#include "hopperdem/measure/field_map.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <numbers>
#include <stdexcept>

#include "hopperdem/geometry/mesh.hpp"
#include "hopperdem/measure/theory.hpp"

namespace hopperdem {
namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

// The largest and smallest eigenvalues of a symmetric D×D tensor (row-major).
template <int D>
std::pair<double, double> extreme_eigenvalues(const Tensor<D>& t) {
  if constexpr (D == 2) {
    const double mean = 0.5 * (t[0] + t[3]), radius = std::hypot(0.5 * (t[0] - t[3]), t[1]);
    return {mean + radius, mean - radius};
  } else {  // trigonometric solution of the characteristic cubic
    const double p1 = t[1] * t[1] + t[2] * t[2] + t[5] * t[5];
    const double q = (t[0] + t[4] + t[8]) / 3.0;
    const double p2 = (t[0] - q) * (t[0] - q) + (t[4] - q) * (t[4] - q) + (t[8] - q) * (t[8] - q) + 2 * p1;
    const double p = std::sqrt(p2 / 6.0);
    if (p < 1e-300) return {q, q};
    Tensor<3> b;
    for (int k = 0; k < 9; ++k) b[k] = (t[k] - (k % 4 == 0 ? q : 0.0)) / p;
    const double det = b[0] * (b[4] * b[8] - b[5] * b[7]) - b[1] * (b[3] * b[8] - b[5] * b[6]) +
                       b[2] * (b[3] * b[7] - b[4] * b[6]);
    const double phi = std::acos(std::clamp(0.5 * det, -1.0, 1.0)) / 3.0;
    const double largest = q + 2 * p * std::cos(phi), smallest = q + 2 * p * std::cos(phi + 2.0 * std::numbers::pi / 3.0);
    return {largest, smallest};
  }
}

}  // namespace

template <int D>
FieldGrid resolve_field_grid(FieldGrid asked, const Settings& s) {
  if (D == 2) {
    if (asked != FieldGrid::automatic && asked != FieldGrid::plane)
      throw std::invalid_argument("fields.grid: a 2D run's map is its plane (\"plane\" or \"automatic\")");
    return FieldGrid::plane;
  }
  if (asked == FieldGrid::plane) throw std::invalid_argument("fields.grid: \"plane\" is for 2D runs; a 3D run's map is \"axisymmetric\" or \"slice\"");
  if (asked != FieldGrid::automatic) return asked;
  const bool round = s.container == ContainerKind::hopper ||
                     (s.container == ContainerKind::mesh &&
                      (s.mesh_shape.kind == BuiltinShape::cone || s.mesh_shape.kind == BuiltinShape::insert));
  return round ? FieldGrid::axisymmetric : FieldGrid::slice;
}

template <int D>
FieldGridGeometry field_grid_geometry(const FieldSettings& f, FieldGrid kind, const Container<D>& c) {
  FieldGridGeometry g;
  g.kind = kind;
  g.spacing = f.spacing;
  if (kind == FieldGrid::axisymmetric) {
    const double radius = std::max({c.upper[0], -c.lower[0], c.upper[1], -c.lower[1]});
    g.columns = std::max(1, static_cast<int>(std::ceil(radius / f.spacing)));
    g.first_lateral = 0.5 * f.spacing;
  } else if (c.periodic.along[0]) {
    // The columns tile one period, none beyond a seam nor short of it: the spacing is the
    // nearest to the asked one that divides the period.
    g.columns = std::max(1, static_cast<int>(std::lround(c.periodic.period[0] / f.spacing)));
    g.spacing = c.periodic.period[0] / g.columns;
    g.first_lateral = c.periodic.lower[0] + 0.5 * g.spacing;
  } else {
    g.columns = std::max(1, static_cast<int>(std::ceil((c.upper[0] - c.lower[0]) / f.spacing)));
    g.first_lateral = 0.5 * (c.lower[0] + c.upper[0]) - 0.5 * (g.columns - 1) * f.spacing;
  }
  if constexpr (D == 3)
    if (kind != FieldGrid::axisymmetric) g.slice_y = 0.5 * (c.lower[1] + c.upper[1]);
  const double bottom = std::max(0.0, c.lower[D - 1]), top = c.upper[D - 1];
  g.rows = std::max(1, static_cast<int>(std::ceil((top - bottom) / g.spacing)));
  g.first_height = bottom + 0.5 * g.spacing;
  return g;
}

// Points on the ring of radius r about the axis: about one per pixel spacing, at least eight.
int ring_points(double r, double spacing) {
  return std::max(8, static_cast<int>(std::ceil(2 * std::numbers::pi * r / spacing)));
}

std::size_t field_sample_count(const FieldGridGeometry& g) {
  if (g.kind != FieldGrid::axisymmetric) return g.pixels();
  std::size_t ring = 0;
  for (int i = 0; i < g.columns; ++i) ring += ring_points(g.lateral(i), g.spacing);
  return ring * g.rows;
}

template <int D>
std::vector<SamplePoint<D>> field_sample_points(const FieldGridGeometry& g) {
  std::vector<SamplePoint<D>> points;
  for (int k = 0; k < g.rows; ++k)
    for (int i = 0; i < g.columns; ++i) {
      const auto pixel = static_cast<std::uint32_t>(k * g.columns + i);
      Vec<D> x{};
      x[D - 1] = g.height(k);
      if (g.kind != FieldGrid::axisymmetric) {
        x[0] = g.lateral(i);
        if constexpr (D == 3) x[1] = g.slice_y;
        points.push_back({x, pixel});
        continue;
      }
      if constexpr (D == 3) {
        const double r = g.lateral(i);
        const int around = ring_points(r, g.spacing);
        for (int m = 0; m < around; ++m) {
          const double angle = 2 * std::numbers::pi * (m + 0.5) / around;
          x[0] = r * std::cos(angle);
          x[1] = r * std::sin(angle);
          points.push_back({x, pixel, 1.0 / around, std::cos(angle), std::sin(angle)});
        }
      }
    }
  return points;
}

const FieldArray& FieldImage::array(const std::string& name) const {
  for (const auto& a : arrays)
    if (a.name == name) return a;
  throw std::out_of_range("no field named " + name);
}

template <int D>
FieldImage derive_fields(const FieldGridGeometry& grid, const CoarseGrainer<D>& grainer) {
  FieldImage image{grid, D, grainer.samples(), {}};
  const std::size_t n = grid.pixels();
  image.arrays.reserve(12);  // the references below stay valid
  auto array = [&](const char* name, int components) -> std::vector<double>& {
    image.arrays.push_back({name, components, std::vector<double>(n * components, 0.0)});
    return image.arrays.back().values;
  };
  auto& density = array("density", 1);
  auto& solid_fraction = array("solid_fraction", 1);
  auto& velocity = array("velocity", D);
  auto& speed = array("speed", 1);
  auto& kinetic_stress = array("kinetic_stress", D * D);
  auto& contact_stress = array("contact_stress", D * D);
  auto& stress = array("stress", D * D);
  auto& pressure = array("pressure", 1);
  auto& shear_stress = array("shear_stress", 1);
  auto& mobilised_friction = array("mobilised_friction", 1);
  auto& boundary_force = array("boundary_force", D);
  // A mixture's fines' share of the mass: the map of its segregation.
  std::vector<double>* fines_fraction = grainer.fines_species() >= 0 ? &array("fines_fraction", 1) : nullptr;
  const double particle_density = theory::particle_density(D);
  for (std::size_t px = 0; px < n; ++px) {
    const CgSums<D> m = grainer.mean(px);
    density[px] = m.density;
    solid_fraction[px] = m.density / particle_density;
    const bool dense = solid_fraction[px] >= 0.01;
    if (fines_fraction) (*fines_fraction)[px] = dense ? m.fines_density / m.density : NAN;
    double speed2 = 0;
    for (int a = 0; a < D; ++a) {
      const double v = dense ? m.momentum[a] / m.density : NAN;
      velocity[px * D + a] = v;
      speed2 += v * v;
      boundary_force[px * D + a] = m.boundary_force[a];
    }
    speed[px] = std::sqrt(speed2);
    Tensor<D> total{}, symmetric{};
    for (int a = 0; a < D; ++a)
      for (int b = 0; b < D; ++b) {
        const int k = a * D + b;
        const double kinetic = dense ? m.momentum_flux[k] - m.momentum[a] * m.momentum[b] / m.density : 0.0;
        kinetic_stress[px * D * D + k] = kinetic;
        contact_stress[px * D * D + k] = m.contact_stress[k];
        total[k] = kinetic + m.contact_stress[k];
        stress[px * D * D + k] = total[k];
      }
    double p = 0;
    for (int a = 0; a < D; ++a) p += total[a * D + a] / D;
    for (int a = 0; a < D; ++a)
      for (int b = 0; b < D; ++b) symmetric[a * D + b] = 0.5 * (total[a * D + b] + total[b * D + a]);
    double j2 = 0;
    for (int a = 0; a < D; ++a)
      for (int b = 0; b < D; ++b) {
        const double deviator = symmetric[a * D + b] - (a == b ? p : 0.0);
        j2 += 0.5 * deviator * deviator;
      }
    pressure[px] = p;
    shear_stress[px] = std::sqrt(j2);
    const auto [largest, smallest] = extreme_eigenvalues<D>(symmetric);
    mobilised_friction[px] = dense && largest + smallest > 0 ? (largest - smallest) / (largest + smallest) : NAN;
  }
  return image;
}

FlowPattern flow_pattern(const FieldImage& image, const Settings& s, double bulk_solid_fraction) {
  const FieldGridGeometry& g = image.grid;
  const auto& fraction = image.array("solid_fraction").values;
  const auto& speed = image.array("speed").values;
  const auto& friction = image.array("mobilised_friction").values;
  const bool axisymmetric = g.kind == FieldGrid::axisymmetric;
  const double half_orifice = 0.5 * s.hopper.orifice;
  FlowPattern f;
  auto pixel = [&](int i, int k) { return static_cast<std::size_t>(k) * g.columns + i; };
  auto in_bed = [&](std::size_t px) { return fraction[px] >= 0.5 * bulk_solid_fraction && !std::isnan(speed[px]); };
  auto volume = [&](int i) { return axisymmetric ? g.lateral(i) : 1.0; };  // a pixel's share of the bed
  // The outlet's speed: the bed's mean over the rows within 1σ of the outlet plane, inside the orifice.
  double moving = 0, weight = 0;
  for (int k = 0; k < g.rows && g.height(k) < 1.0; ++k)
    for (int i = 0; i < g.columns; ++i)
      if (std::abs(g.lateral(i)) < half_orifice && !std::isnan(speed[pixel(i, k)])) {
        moving += fraction[pixel(i, k)] * volume(i) * speed[pixel(i, k)];
        weight += fraction[pixel(i, k)] * volume(i);
      }
  f.outlet_speed = weight > 0 ? moving / weight : 0.0;
  const double slow = s.fields.stagnant_fraction * f.outlet_speed;
  double bed = 0, stagnant = 0;
  std::vector<double> frictions;
  int top_row = -1;
  for (int k = 0; k < g.rows; ++k)
    for (int i = 0; i < g.columns; ++i) {
      const std::size_t px = pixel(i, k);
      if (!in_bed(px)) continue;
      top_row = std::max(top_row, k);
      const bool still = speed[px] < slow;
      bed += volume(i);
      stagnant += still * volume(i);
      const bool beside_wall = i + 1 < g.columns && !in_bed(pixel(i + 1, k));  // its kernel is cut by the wall
      if (!still && !beside_wall && g.height(k) > 1.0 && !std::isnan(friction[px])) frictions.push_back(friction[px]);
    }
  f.stagnant_fraction = bed > 0 ? stagnant / bed : 0.0;
  if (!frictions.empty()) {  // where the flowing bed yields: its upper tail, not the plug's median
    const auto yielding = frictions.begin() + static_cast<std::ptrdiff_t>(0.9 * (frictions.size() - 1));
    std::nth_element(frictions.begin(), yielding, frictions.end());
    f.internal_friction_angle = std::asin(std::clamp(*yielding, 0.0, 1.0)) / kDegree;
  }
  if (s.fields.internal_friction_angle > 0) {
    f.internal_friction_angle = s.fields.internal_friction_angle;
    f.measured_internal_friction = false;
  }
  // The wall, per side (r ≥ 0 only when axisymmetric): each row's outermost bed pixel, from the
  // bed's lowest row to its top, is against the wall (a cone's, or a flat bottom's corner). Runs
  // of stagnant wall pixels a particle long or more are where the bed rests on the wall, anywhere
  // along it: Jenike's funnel flow. Each pixel's share of the wall's length is the distance to
  // the row's below.
  int sides = 0;
  double dead_height = 0, angle = 0, wall_length = 0, stagnant_length = 0;
  for (const int side : axisymmetric ? std::vector<int>{1} : std::vector<int>{-1, 1}) {
    ++sides;
    struct WallPixel {
      double lateral, height, length;
      bool still;
    };
    std::vector<WallPixel> wall;
    for (int k = 0; k <= top_row; ++k) {
      int outer = -1;
      for (int i = 0; i < g.columns; ++i) {
        const double x = g.lateral(i);
        if ((side > 0 ? x >= 0 : x <= 0) && in_bed(pixel(i, k)) &&
            (outer < 0 || std::abs(x) > std::abs(g.lateral(outer))))
          outer = i;
      }
      if (outer < 0) continue;
      const double x = std::abs(g.lateral(outer)), z = g.height(k);
      const double length = wall.empty() ? g.spacing : std::hypot(x - wall.back().lateral, z - wall.back().height);
      wall.push_back({x, z, length, speed[pixel(outer, k)] < slow});
      wall_length += length;
    }
    bool lowest = true;
    for (std::size_t a = 0; a < wall.size();) {
      if (!wall[a].still) {
        ++a;
        continue;
      }
      std::size_t b = a;
      double length = 0;
      for (; b < wall.size() && wall[b].still; ++b) length += wall[b].length;
      if (length >= 1.0) {
        f.stagnant_wall.push_back({side, side * wall[a].lateral, wall[a].height - 0.5 * g.spacing,
                                   side * wall[b - 1].lateral, wall[b - 1].height + 0.5 * g.spacing, length});
        stagnant_length += length;
        if (lowest) {
          const double top = wall[b - 1].height + 0.5 * g.spacing, out = wall[b - 1].lateral + 0.5 * g.spacing;
          dead_height += top;
          if (out > half_orifice) angle += std::atan2(top, out - half_orifice) / kDegree;
          lowest = false;
        }
      }
      a = b;
    }
  }
  f.stagnant_wall_fraction = wall_length > 0 ? stagnant_length / wall_length : 0.0;
  f.dead_zone_height = dead_height / sides;
  if (angle > 0) f.boundary_angle = angle / sides;
  // Mass-flow index at a quarter, half and three quarters of the bed's height: the speed of
  // the wall pixel over the speed on the axis.
  if (top_row > 0)
    for (const double share : {0.25, 0.5, 0.75}) {
      const int k = static_cast<int>(share * top_row);
      int axis = -1, wall = -1;
      for (int i = 0; i < g.columns; ++i) {
        if (!in_bed(pixel(i, k))) continue;
        if (axis < 0 || std::abs(g.lateral(i)) < std::abs(g.lateral(axis))) axis = i;
        if (wall < 0 || std::abs(g.lateral(i)) > std::abs(g.lateral(wall))) wall = i;
      }
      if (axis >= 0 && wall != axis && speed[pixel(axis, k)] > 0)
        f.mass_flow_index.emplace_back(g.height(k), speed[pixel(wall, k)] / speed[pixel(axis, k)]);
    }
  // Jenike's distinction: in mass flow all of the bed moves, in funnel flow some rests against
  // the wall (a stretch a particle long); with the outlet at rest, neither.
  f.verdict = !(f.outlet_speed >= kNoFlowOutletSpeed) ? "no flow"
              : f.stagnant_wall.empty()               ? "mass flow"
                                                      : "funnel flow";
  if (f.verdict == "no flow") {  // a pattern of noise: nothing is stagnant relative to a still outlet
    f.stagnant_wall.clear();
    f.stagnant_wall_fraction = f.dead_zone_height = 0;
    f.boundary_angle.reset();
  }
  return f;
}

namespace {

nlohmann::ordered_json json_stagnant_wall(const std::vector<StagnantWall>& stretches) {
  nlohmann::ordered_json out = nlohmann::ordered_json::array();
  for (const StagnantWall& w : stretches)
    out.push_back({{"side", w.side},
                   {"from", {w.from_lateral, w.from_height}},
                   {"to", {w.to_lateral, w.to_height}},
                   {"length", w.length}});
  return out;
}

}  // namespace

nlohmann::ordered_json flow_pattern_summary(const FlowPattern& f, const Settings& s, int dimension, bool axisymmetric) {
  nlohmann::ordered_json out = {{"verdict", f.verdict},
                                {"outlet_speed", f.outlet_speed},
                                {"stagnant_speed_fraction", s.fields.stagnant_fraction},
                                {"stagnant_fraction", f.stagnant_fraction},
                                {"stagnant_wall_fraction", f.stagnant_wall_fraction},
                                {"stagnant_wall", json_stagnant_wall(f.stagnant_wall)},
                                {"dead_zone_height", f.dead_zone_height},
                                {"boundary_angle", f.boundary_angle ? nlohmann::ordered_json(*f.boundary_angle) : nullptr},
                                {"rose_tanaka_beta", s.rose_tanaka_beta}};
  for (const auto& [height, index] : f.mass_flow_index) out["mass_flow_index"].push_back({{"height", height}, {"index", index}});
  const double wall_angle = std::atan(s.wall_pair.friction) / kDegree;
  out["internal_friction_angle"] = f.internal_friction_angle;
  out["internal_friction_angle_source"] = f.measured_internal_friction ? "measured" : "set";
  out["wall_friction_angle"] = wall_angle;
  out["note"] = fmt::format(
      "stagnant: a pixel's mean speed below stagnant_speed_fraction of the outlet's; verdict: funnel flow where "
      "the bed rests on the wall (stagnant_wall: runs of each row's outermost bed pixel, a particle long or more; "
      "from and to: (lateral, height)), no flow where the outlet's speed is below {} sqrt(g sigma)",
      kNoFlowOutletSpeed);
  // A cohesive bed's stress ratio may reach 1 (a measured δ of 90°): Jenike's closed form has no boundary there.
  if (dimension == 3 && axisymmetric && s.container == ContainerKind::hopper && f.internal_friction_angle > 0 &&
      f.internal_friction_angle < 90) {
    const double critical = theory::jenike_critical_half_angle(f.internal_friction_angle, wall_angle);
    out["jenike"] = {{"critical_half_angle", critical},
                     {"half_angle", s.hopper.half_angle},
                     {"verdict", s.hopper.half_angle < critical ? "mass flow" : "funnel flow"},
                     {"note", "conical hopper, Jenike's boundary in closed form (Leung et al. 2019, PHYSICS section 5)"}};
  }
  return out;
}

template FieldGrid resolve_field_grid<2>(FieldGrid, const Settings&);
template FieldGrid resolve_field_grid<3>(FieldGrid, const Settings&);
template FieldGridGeometry field_grid_geometry(const FieldSettings&, FieldGrid, const Container<2>&);
template FieldGridGeometry field_grid_geometry(const FieldSettings&, FieldGrid, const Container<3>&);
template std::vector<SamplePoint<2>> field_sample_points<2>(const FieldGridGeometry&);
template std::vector<SamplePoint<3>> field_sample_points<3>(const FieldGridGeometry&);
template FieldImage derive_fields(const FieldGridGeometry&, const CoarseGrainer<2>&);
template FieldImage derive_fields(const FieldGridGeometry&, const CoarseGrainer<3>&);

}  // namespace hopperdem
