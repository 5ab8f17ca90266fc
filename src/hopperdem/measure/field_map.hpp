#pragma once
// Coarse-grained fields on a map of the hopper (issue 12): the pixels of an r–z half-plane
// (axisymmetric containers, fields averaged over the azimuth), of the x–y plane (2D), or of the
// x–z slice through the middle (other 3D shapes); a map's sums over a time window, its derived
// fields (velocity, stresses, pressure, shear stress, mobilised friction), and the flow pattern
// read from them: the stagnant zone, its boundary angle, the mass-flow index and the verdict,
// beside Jenike's mass-flow boundary for cones.
#include <cmath>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "hopperdem/geometry/container.hpp"
#include "hopperdem/measure/coarse_grain.hpp"
#include "hopperdem/sim/settings.hpp"

namespace hopperdem {

// The map's geometry: columns × rows square pixels of side `spacing`; column i's centre at
// lateral = first_lateral + i·spacing (r, or x), row k's at height = first_height + k·spacing.
struct FieldGridGeometry {
  FieldGrid kind = FieldGrid::plane;
  int columns = 0, rows = 0;
  double spacing = 0.5, first_lateral = 0, first_height = 0;
  double slice_y = 0;  // the slice's plane (3D slice)
  std::size_t pixels() const { return static_cast<std::size_t>(columns) * rows; }
  double lateral(int i) const { return first_lateral + i * spacing; }
  double height(int k) const { return first_height + k * spacing; }
};

// The grid `automatic` resolves to for a container: 2D plane; 3D axisymmetric for the
// analytic hopper and the built-in cone and insert; a slice otherwise.
template <int D>
FieldGrid resolve_field_grid(FieldGrid asked, const Settings& s);

template <int D>
FieldGridGeometry field_grid_geometry(const FieldSettings& f, FieldGrid kind, const Container<D>& c);

// The sample points of a grid (3D axisymmetric: rings of points about the axis, about one per
// pixel spacing along each ring, each carrying its rotation into (r, θ, z)).
template <int D>
std::vector<SamplePoint<D>> field_sample_points(const FieldGridGeometry& g);

// How many points field_sample_points makes, without making them (the memory estimate).
std::size_t field_sample_count(const FieldGridGeometry& g);

// One named array of a map: `components` values per pixel, row-major (rows of columns).
struct FieldArray {
  std::string name;
  int components = 1;
  std::vector<double> values;
};

// The time-averaged fields of a window, derived from its sums. Stresses are compression-
// positive; where the solid fraction is below 1 %, velocity and stress ratios are NaN.
struct FieldImage {
  FieldGridGeometry grid;
  int dimension = 3;
  std::uint64_t samples = 0;
  std::vector<FieldArray> arrays;
  const FieldArray& array(const std::string& name) const;
};

template <int D>
FieldImage derive_fields(const FieldGridGeometry& grid, const CoarseGrainer<D>& grainer);

// A stretch of the wall along which the bed rests: from its lowest wall pixel's (lateral,
// height) to its highest, its length along the wall, and the side (-1 left, 1 right; 1 is the
// wall of an axisymmetric map).
struct StagnantWall {
  int side = 1;
  double from_lateral = 0, from_height = 0, to_lateral = 0, to_height = 0, length = 0;
};

// Below this outlet speed (sqrt(g sigma)) nothing flowed: a grain there moves one diameter in
// a hundred time units.
inline constexpr double kNoFlowOutletSpeed = 0.01;

// The flow pattern of a discharging window (summary.json "flow_pattern").
struct FlowPattern {
  double outlet_speed = 0;
  double stagnant_fraction = 0;       // of the bed's volume (area in 2D)
  // The wall pixels (each row's outermost bed pixel, per side) where the bed rests: the stretches
  // at least one particle long, and their share of the wall's length in the bed.
  std::vector<StagnantWall> stagnant_wall;
  double stagnant_wall_fraction = 0;
  double dead_zone_height = 0;  // the top of the lowest stagnant stretch (mean over the sides; 0 for a side without)
  std::optional<double> boundary_angle;  // from the horizontal: the orifice's edge to that top
  std::vector<std::pair<double, double>> mass_flow_index;  // (height, wall speed / axis speed)
  double internal_friction_angle = 0;  // δ, set, or measured: the 90th percentile of the flowing bed's
                                       // mobilised friction (σ1 − σ3)/(σ1 + σ3) = sin δ where it yields
  bool measured_internal_friction = true;
  std::string verdict;  // "mass flow", "funnel flow" (a stagnant stretch on the wall) or "no flow"
};

FlowPattern flow_pattern(const FieldImage& image, const Settings& s, double bulk_solid_fraction);

// The "flow_pattern" block: the pattern, Rose & Tanaka's β beside the boundary angle, and (for
// cones) Jenike's critical half-angle for the run's μ_w and δ with its own verdict.
nlohmann::ordered_json flow_pattern_summary(const FlowPattern& f, const Settings& s, int dimension, bool axisymmetric);

}  // namespace hopperdem
