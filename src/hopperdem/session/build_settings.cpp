// A scenario's resolved values → Settings (scenario_values.hpp).
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "hopperdem/errors.hpp"
#include "hopperdem/io/stl.hpp"
#include "hopperdem/session/scenario_values.hpp"
#include "hopperdem/sim/engine.hpp"

namespace hopperdem::io {

namespace {

// Each mesh surface's wall material: contact.wall_*, with its [mesh.materials.NAME] keys.
std::vector<MaterialPair> surface_pairs(const Settings& s, const std::vector<SurfaceMaterialSpec>& materials,
                                        const std::string& source) {
  std::vector<MaterialPair> pairs(s.mesh_surfaces.size(), s.wall_pair);
  std::vector<std::string> names;
  for (const MeshSurface& surface : s.mesh_surfaces) names.push_back(surface.name);
  for (const SurfaceMaterialSpec& material : materials) {
    const auto found = std::find(names.begin(), names.end(), material.surface);
    if (found == names.end())
      fail(source, fmt::format("[mesh.materials.{}] names no surface (the surfaces: {})", material.surface,
                               fmt::join(names, ", ")));
    MaterialPair& pair = pairs[found - names.begin()];
    for (const auto& [key, value] : material.values) pair.*(material_key(key)->field) = value;
  }
  return pairs;
}

// The wall motions checked against the walls they name (patch_motions), their axes and
// directions normalised here, once: a resumed run reads them as given and gets the same bits.
template <int D>
void checked_motions(Settings& s, const std::vector<WallPatch<D>>& patches, const std::string& source,
                     const std::string& tables) {
  try {
    patch_motions(patches, s.wall_motions);
  } catch (const InputError& e) {
    fail(source, fmt::format("{} ({})", e.what(), tables));
  }
  for (NamedMotion& named : s.wall_motions) {
    WallMotion& m = named.motion;
    m.axis = (1.0 / norm(m.axis)) * m.axis;
    m.direction = (1.0 / norm(m.direction)) * m.direction;
  }
}

// A surface's STL file, placed: scaled, rotated about x, then y, then z, then offset.
MeshSurface placed_surface(const MeshSurfaceSpec& spec) {
  MeshSurface surface{spec.name, read_stl(spec.file), spec.gate};
  const double degree = std::numbers::pi / 180.0;
  for (Vec3& x : surface.mesh.vertices) {
    x = spec.scale * x;
    for (int axis = 0; axis < 3; ++axis) {
      const double c = std::cos(spec.rotation[axis] * degree), s = std::sin(spec.rotation[axis] * degree);
      const int a = (axis + 1) % 3, b = (axis + 2) % 3;
      const double xa = x[a], xb = x[b];
      x[a] = c * xa - s * xb;
      x[b] = s * xa + c * xb;
    }
    for (int k = 0; k < 3; ++k) x[k] += spec.offset[k];
  }
  return surface;
}

// mesh.shape's measures, checked against the hopper's (hopper.* already is).
MeshShape mesh_shape(const std::map<std::string, SettingValue>& v, const std::string& source, const HopperShape& hopper) {
  const std::string kind = get<std::string>(v, "mesh.shape");
  MeshShape m;
  m.kind = static_cast<BuiltinShape>(std::find(kBuiltinShapeNames.begin(), kBuiltinShapeNames.end(), kind) -
                                     kBuiltinShapeNames.begin());  // the registry allows only these
  m.segments = static_cast<int>(get<std::int64_t>(v, "mesh.segments"));
  m.cell = get<double>(v, "mesh.cell");
  m.depth = get<double>(v, "mesh.depth");
  m.insert_diameter = get<double>(v, "mesh.insert_diameter");
  m.insert_height = get<double>(v, "mesh.insert_height");
  m.insert_angle = get<double>(v, "mesh.insert_angle");
  m.eccentricity = get<double>(v, "mesh.eccentricity");
  const double radius = 0.5 * hopper.diameter;
  if (m.kind == BuiltinShape::eccentric && std::abs(m.eccentricity) + 0.5 * hopper.orifice >= radius)
    fail(source, fmt::format("mesh.eccentricity = {} puts the orifice (diameter {}) outside the base: |e| + B/2 must "
                             "be below D/2 = {}",
                             m.eccentricity, hopper.orifice, radius));
  if (m.kind == BuiltinShape::insert) {
    if (m.insert_diameter >= hopper.diameter)
      fail(source, fmt::format("mesh.insert_diameter = {} must be smaller than hopper.diameter = {}", m.insert_diameter,
                               hopper.diameter));
    if (m.insert_height >= hopper.height)
      fail(source, fmt::format("mesh.insert_height = {} must be below hopper.height = {}", m.insert_height,
                               hopper.height));
  }
  return m;
}

// particles.distribution and its keys: SPEC's uniform δ, a discrete mixture (each size in (0, 1],
// the largest particle being σ; fractions by number or mass, normalised), or a lognormal kept
// within [particles.size_min, 1].
SizeDistribution size_distribution(const std::map<std::string, SettingValue>& v, const std::string& source, int dimension) {
  SizeDistribution d;
  d.polydispersity = get<double>(v, "particles.polydispersity");
  const std::string kind = get<std::string>(v, "particles.distribution");
  const auto& sizes = get<std::vector<double>>(v, "particles.sizes");
  const auto& fractions = get<std::vector<double>>(v, "particles.fractions");
  if (kind != "discrete" && (!sizes.empty() || !fractions.empty()))
    fail(source, fmt::format("particles.sizes and particles.fractions are for particles.distribution = \"discrete\" "
                             "(it is \"{}\")",
                             kind));
  if (kind == "discrete") {
    d.kind = SizeKind::discrete;
    if (sizes.empty() || sizes.size() != fractions.size())
      fail(source, fmt::format("particles.distribution = \"discrete\" needs particles.sizes and particles.fractions "
                               "of the same length, one per species (got {} sizes and {} fractions)",
                               sizes.size(), fractions.size()));
    double total = 0;
    for (std::size_t k = 0; k < sizes.size(); ++k) {
      if (!(sizes[k] > 0 && sizes[k] <= 1))
        fail(source, fmt::format("particles.sizes[{}] = {} must be in (0, 1]: sigma is the largest diameter", k, sizes[k]));
      for (std::size_t j = 0; j < k; ++j)
        if (sizes[j] == sizes[k]) fail(source, fmt::format("particles.sizes lists {} twice", sizes[k]));
      if (!(fractions[k] >= 0)) fail(source, fmt::format("particles.fractions[{}] = {} must be >= 0", k, fractions[k]));
      total += fractions[k];
    }
    if (!(total > 0)) fail(source, "particles.fractions must not all be 0");
    d.sizes = sizes;
    if (get<std::string>(v, "particles.fractions_by") == "mass") {
      d.number_fractions = number_fractions_from_mass(sizes, fractions, dimension);
    } else {
      for (const double f : fractions) d.number_fractions.push_back(f / total);
    }
  } else if (kind == "lognormal") {
    d.kind = SizeKind::lognormal;
    d.median = get<double>(v, "particles.median");
    d.spread = get<double>(v, "particles.spread");
    d.smallest_size = get<double>(v, "particles.size_min");
    if (d.smallest_size >= 1.0 || d.median < d.smallest_size)
      fail(source, fmt::format("particles.size_min = {} must be below 1 and at most particles.median = {}",
                               d.smallest_size, d.median));
  }
  return d;
}

// A cohesion model with something to attract by, and what it needs: JKR the Hertz law, a bridge
// both its volume and its surface tension, a wetting angle below 90 degrees.
void check_cohesion(const Settings& s, const std::string& law, const std::string& source) {
  if (std::holds_alternative<NoCohesion>(s.cohesion)) return;
  const bool jkr = std::holds_alternative<JkrCohesion>(s.cohesion);
  if (jkr && law != "hertz")
    fail(source, fmt::format("contact.cohesion = \"jkr\" is the Hertz contact's adhesion (its E* and R*), not the "
                             "\"{}\" law's: set contact.law = \"hertz\" (with contact.hertz.modulus), or use "
                             "contact.cohesion = \"liquid_bridge\", which goes with any law",
                             law));
  std::vector<std::pair<std::string, const MaterialPair*>> pairs{{"contact.", &s.particle_pair},
                                                                  {"contact.wall_", &s.wall_pair}};
  for (std::size_t k = 0; k < s.surface_pairs.size(); ++k)
    pairs.push_back({fmt::format("[mesh.materials.{}] ", s.mesh_surfaces[k].name), &s.surface_pairs[k]});
  bool attracts = false;
  for (const auto& [prefix, pair] : pairs) {
    if (jkr) {
      attracts = attracts || pair->surface_energy > 0.0;
      continue;
    }
    if ((pair->bridge_volume > 0.0) != (pair->surface_tension > 0.0))
      fail(source, fmt::format("{}bridge_volume = {} and {}surface_tension = {}: a liquid bridge needs both (or "
                               "neither, for a dry surface)",
                               prefix, pair->bridge_volume, prefix, pair->surface_tension));
    if (pair->contact_angle >= 90.0)
      fail(source, fmt::format("{}contact_angle = {} degrees: a bridge wets below 90 degrees (at 90 or more its "
                               "meniscus pushes the grains apart)",
                               prefix, pair->contact_angle));
    attracts = attracts || pair->bridge_volume > 0.0;
  }
  if (!attracts)
    fail(source, jkr ? "contact.cohesion = \"jkr\" attracts nothing with contact.surface_energy = 0 and "
                       "contact.wall_surface_energy = 0: give Gamma (e.g. 1), or contact.cohesion = \"none\""
                     : "contact.cohesion = \"liquid_bridge\" attracts nothing with contact.bridge_volume = 0 and "
                       "contact.wall_bridge_volume = 0: give V and gamma (e.g. 0.001 and 1), or contact.cohesion = \"none\"");
}

}  // namespace

std::vector<std::string> unused_model_keys(const Settings& s) {
  struct Key {
    const char* name;
    double value;
    bool read;
    const char* model;
  };
  const bool rolling = !std::holds_alternative<NoRolling>(s.rolling), epsd = std::holds_alternative<EpsdRolling>(s.rolling);
  const bool jkr = std::holds_alternative<JkrCohesion>(s.cohesion), bridge = std::holds_alternative<LiquidBridge>(s.cohesion);
  const MaterialPair& p = s.particle_pair;
  const MaterialPair& w = s.wall_pair;
  const char* any_rolling = "contact.rolling = \"constant\" or \"epsd\"";
  std::vector<std::string> unused;
  for (const Key& key : {Key{"contact.rolling_friction", p.rolling_friction, rolling, any_rolling},
                         Key{"contact.wall_rolling_friction", w.rolling_friction, rolling, any_rolling},
                         Key{"contact.rolling_stiffness", p.rolling_stiffness, epsd, "contact.rolling = \"epsd\""},
                         Key{"contact.wall_rolling_stiffness", w.rolling_stiffness, epsd, "contact.rolling = \"epsd\""},
                         Key{"contact.surface_energy", p.surface_energy, jkr, "contact.cohesion = \"jkr\""},
                         Key{"contact.wall_surface_energy", w.surface_energy, jkr, "contact.cohesion = \"jkr\""},
                         Key{"contact.bridge_volume", p.bridge_volume, bridge, "contact.cohesion = \"liquid_bridge\""},
                         Key{"contact.wall_bridge_volume", w.bridge_volume, bridge, "contact.cohesion = \"liquid_bridge\""},
                         Key{"contact.surface_tension", p.surface_tension, bridge, "contact.cohesion = \"liquid_bridge\""},
                         Key{"contact.wall_surface_tension", w.surface_tension, bridge, "contact.cohesion = \"liquid_bridge\""}})
    if (key.value > 0.0 && !key.read)
      unused.push_back(fmt::format("{} = {} is read only with {}: this run does not use it", key.name, key.value, key.model));
  return unused;
}

Settings build_settings(const std::map<std::string, SettingValue>& v, const std::string& source,
                        const std::filesystem::path& base_directory, const std::vector<MeshSurfaceSpec>& meshes,
                        const std::vector<SurfaceMaterialSpec>& materials, const std::vector<NamedMotion>& box_motions,
                        const std::vector<NamedMotion>& mesh_motions) {
  auto real = [&](const char* key) { return get<double>(v, key); };
  auto text = [&](const char* key) { return get<std::string>(v, key); };
  // Every plain setting goes where its registry row says (SettingSpec::assign); what follows
  // composes the others (the size distribution, the meshes, the normal law) and cross-checks.
  Settings s;
  for (const SettingSpec& spec : setting_registry())
    if (spec.assign) spec.assign(s, v.at(spec.key));
  if (!s.gravity.empty() && static_cast<int>(s.gravity.size()) != s.dimension)
    fail(source, fmt::format("setting 'simulation.gravity' has {} components; a {}D run needs {}", s.gravity.size(),
                             s.dimension, s.dimension));
  s.sizes = size_distribution(v, source, s.dimension);

  const std::string kind = text("container.kind");
  const std::string shape = text("mesh.shape");
  if (s.container == ContainerKind::hopper || (shape != "none" && shape != "drum")) {
    if (s.hopper.orifice >= s.hopper.diameter)
      fail(source, fmt::format("hopper.orifice = {} must be smaller than hopper.diameter = {} (B < D)",
                               s.hopper.orifice, s.hopper.diameter));
    // A unit slip (0.006 for "6 mm") reads as an outlet of a hundredth of a grain: lengths are in
    // sigma, the largest diameter, and no grain passes an outlet narrower than the smallest.
    if (s.hopper.orifice < s.sizes.smallest())
      fail(source, fmt::format("hopper.orifice = {} is narrower than the smallest particle ({:.4g} sigma): lengths "
                               "are in sigma, the largest diameter (an outlet of 6 particles is hopper.orifice = 6)",
                               s.hopper.orifice, s.sizes.smallest()));
    const double transition = hopper_geometry(s.hopper, 3).transition_height;
    if (transition >= s.hopper.height)
      fail(source, fmt::format("hopper.height = {} must exceed the converging section's height {:.4g} "
                               "((D - B)/2 / tan(alpha))",
                               s.hopper.height, transition));
  }

  s.mesh_shape = mesh_shape(v, source, s.hopper);
  if (s.container == ContainerKind::mesh) {
    if (s.dimension != 3) fail(source, "container.kind = \"mesh\" is for spheres: it needs simulation.dimension = 3");
    if (meshes.empty() && shape == "none")
      fail(source, "container.kind = \"mesh\" needs its surfaces: a built-in mesh.shape or one [[mesh.surfaces]] "
                   "entry per STL file");
    s.mesh_surfaces = builtin_mesh(s.hopper, s.mesh_shape);
    for (const MeshSurfaceSpec& spec : meshes) s.mesh_surfaces.push_back(placed_surface(spec));
    if (std::count_if(s.mesh_surfaces.begin(), s.mesh_surfaces.end(), [](const MeshSurface& m) { return m.gate; }) > 1)
      fail(source, shape == "none" ? "only one of the [[mesh.surfaces]] may be the gate"
                                   : fmt::format("mesh.shape = \"{}\" has its gate: no [[mesh.surfaces]] may be one",
                                                 shape));
    const std::vector<double> direction = get<std::vector<double>>(v, "mesh.gate_direction");
    const double length = direction.size() == 3 ? std::hypot(direction[0], direction[1], direction[2]) : 0.0;
    if (!(length > 0.0) || !std::isfinite(length))
      fail(source, fmt::format("mesh.gate_direction = [{}] must be three numbers, not all zero",
                               fmt::join(direction, ", ")));
    s.gate_direction = {direction[0] / length, direction[1] / length, direction[2] / length};
    if (s.gate_speed > 0.0 && std::none_of(s.mesh_surfaces.begin(), s.mesh_surfaces.end(),
                                           [](const MeshSurface& m) { return m.gate; }))
      fail(source, fmt::format("mesh.gate_speed = {} needs a gate: a mesh.shape, or a [[mesh.surfaces]] entry "
                               "with gate = true",
                               s.gate_speed));
    const Container<3> walls = build_mesh_container(s.mesh_surfaces, s.feature_angle);
    if (const std::string problem = outlet_problem(walls); !problem.empty())
      fail(source, "container.kind = \"mesh\": " + problem);
    s.wall_motions = mesh_motions;
    for (const MeshSurfaceSpec& spec : meshes)
      if (spec.motion.kind != MotionKind::none) s.wall_motions.push_back({spec.name, spec.motion});
    checked_motions(s, walls.patches, source, "[mesh.motions] or [[mesh.surfaces]]");
  } else if (real("mesh.gate_speed") > 0.0) {
    fail(source, fmt::format("mesh.gate_speed = {} slides a mesh's gate: it needs container.kind = \"mesh\" (the "
                             "analytic hoppers' gate is removed at time.open)",
                             real("mesh.gate_speed")));
  } else if (!meshes.empty() || shape != "none" || !materials.empty() || !mesh_motions.empty()) {
    fail(source, fmt::format("{} only read with container.kind = \"mesh\" (here \"{}\")",
                             !meshes.empty()        ? "[[mesh.surfaces]] are"
                             : shape != "none"      ? "mesh.shape is"
                             : !materials.empty()   ? "[mesh.materials] are"
                                                    : "[mesh.motions] are",
                             kind));
  }
  if (s.container == ContainerKind::box) {
    s.wall_motions = box_motions;
    if (s.dimension == 2) checked_motions(s, build_box<2>(s.box).patches, source, "[box.motions]");
    else checked_motions(s, build_box<3>(s.box).patches, source, "[box.motions]");
  } else if (!box_motions.empty()) {
    fail(source, fmt::format("[box.motions.{}] is only read with container.kind = \"box\" (here \"{}\"){}",
                             box_motions.front().wall, kind,
                             s.container == ContainerKind::mesh ? ": a mesh surface's motion is [mesh.motions.NAME]"
                                                                : ": the analytic hopper's walls do not move (a mesh "
                                                                  "hopper's do: container.kind = \"mesh\")"));
  }
  const std::string law = text("contact.law");
  if (law == "hertz") s.law = HertzLaw{real("contact.hertz.modulus")};
  else if (law == "hooke") s.law = HookeLaw{real("contact.hooke.stiffness")};
  else {
    const double n = real("contact.ci.exponent");
    const double ratio = text("contact.ci.cutoff") == "force"
                             ? ContinuousLaw::ratio_for_cutoff_force(n, real("contact.ci.cutoff_force"))
                             : real("contact.ci.cutoff_separation");
    s.law = ContinuousLaw{n, ratio};
  }
  if (s.container == ContainerKind::mesh) s.surface_pairs = surface_pairs(s, materials, source);
  if (!std::holds_alternative<NoRolling>(s.rolling)) {
    bool resisted = s.particle_pair.rolling_friction > 0.0 || s.wall_pair.rolling_friction > 0.0;
    for (const MaterialPair& pair : s.surface_pairs) resisted = resisted || pair.rolling_friction > 0.0;
    if (!resisted)
      fail(source, fmt::format("contact.rolling = \"{}\" resists nothing with contact.rolling_friction = 0 and "
                               "contact.wall_rolling_friction = 0: give mu_r (e.g. 0.1), or contact.rolling = \"none\"",
                               text("contact.rolling")));
  }
  check_cohesion(s, law, source);

  if (s.stop <= s.open)
    fail(source, fmt::format("time.stop = {} must be later than time.open = {}", s.stop, s.open));

  if (s.fill.feed && s.fill.method != FillMethod::gradual)
    fail(source, "fill.feed = true needs fill.method = \"gradual\" (the feed is the gradual inserter going on)");
  if (s.fill.feed_width > 0.0 && s.fill.feed_width < 2.0 * cutoff_ratio(s.law))
    fail(source, fmt::format("fill.feed_width = {} is too narrow: a particle and the walls' reach need at least {:.4g} "
                             "sigma (0 = the whole cross-section)",
                             s.fill.feed_width, 2.0 * cutoff_ratio(s.law)));
  const double reach = cutoff_ratio(s.law);
  if (s.fill.method == FillMethod::lattice && s.fill.lattice_spacing < reach)
    fail(source, fmt::format("fill.lattice_spacing = {} must be at least the contact cut-off {:.4g} sigma",
                             s.fill.lattice_spacing, reach));
  const std::string file = text("particles.file");
  if (s.fill.method == FillMethod::file) {
    if (file.empty()) fail(source, "fill.method = \"file\" needs particles.file");
    const std::filesystem::path path = std::filesystem::path(file).is_absolute() ? std::filesystem::path(file) : base_directory / file;
    s.fill.file = path.string();
  } else if (!file.empty()) {
    fail(source, fmt::format("particles.file = \"{}\" is only read with fill.method = \"file\"", file));
  }

  for (const auto& [key, w] : {std::pair{"measure.static_window", s.static_window},
                               std::pair{"measure.dynamic_window", s.dynamic_window}})
    if (w.size() != 2 || w[1] <= w[0])
      fail(source, fmt::format("setting '{}' = [{}] must be [start, end] with end > start", key, fmt::join(w, ", ")));
  if (s.region_top <= s.region_bottom)
    fail(source, fmt::format("measure.region_top = {} must exceed measure.region_bottom = {}", s.region_top,
                             s.region_bottom));
  const std::string grid = text("fields.grid");
  if ((s.dimension == 2) != (s.fields.grid == FieldGrid::plane) && s.fields.grid != FieldGrid::automatic)
    fail(source, fmt::format("fields.grid = \"{}\" does not fit a {}D run: 2D maps are \"plane\", 3D maps "
                             "\"axisymmetric\" or \"slice\" (or \"automatic\")",
                             grid, s.dimension));
  if (s.precision == Precision::mixed && !s.vector_pass)
    fail(source, "simulation.precision = \"mixed\" needs simulation.vector_pass = true: the contact one at a time "
                 "is the double reference");
  if (s.periodic.any() && s.container == ContainerKind::hopper)
    fail(source, fmt::format("periodic.{} = true needs container.kind = \"box\" or \"mesh\" (here \"hopper\"): the "
                             "analytic hopper's walls close it all round (a slot of periodic depth is mesh.shape = "
                             "\"wedge\" with periodic.y)",
                             s.periodic.x ? "x" : "y"));
  if (s.periodic.y && s.dimension == 2)
    fail(source, "periodic.y = true is for spheres: a 2D run's horizontal axis is x (periodic.x)");
  if (s.chute.enabled()) {
    if (s.container != ContainerKind::box || !s.periodic.x)
      fail(source, fmt::format("chute.angle = {} needs container.kind = \"box\" with periodic.x = true (here \"{}\"{}): "
                               "the chute's flow runs down the slope along x and re-enters at the top",
                               s.chute.angle, kind, s.periodic.x ? "" : ", periodic.x = false"));
    if (!s.gravity.empty())
      fail(source, fmt::format("chute.angle = {} turns gravity itself: leave simulation.gravity = [{}] out (its "
                               "strength is 1)",
                               s.chute.angle, fmt::join(s.gravity, ", ")));
    const double theta = s.chute.angle * std::numbers::pi / 180.0;
    s.gravity.assign(s.dimension, 0.0);
    s.gravity.front() = std::sin(theta);
    s.gravity.back() = -std::cos(theta);
    const double base_top = s.chute.base == ChuteBase::rough ? s.chute.base_diameter * (1.0 + s.chute.base_roughness) : 0.0;
    if (s.fill.method == FillMethod::lattice && s.fill.lattice_bottom < base_top + 0.5 * s.fill.lattice_spacing)
      fail(source, fmt::format("fill.lattice_bottom = {} lies in the chute's rough base (its tops reach {:.4g}): "
                               "raise it to at least {:.4g}",
                               s.fill.lattice_bottom, base_top, base_top + 0.5 * s.fill.lattice_spacing));
  } else if (s.chute.base != ChuteBase::flat) {
    fail(source, "chute.base = \"rough\" is a chute's floor: it needs chute.angle > 0");
  }
  if (s.clogging.enabled && s.container != ContainerKind::hopper)
    fail(source, fmt::format("clogging.enabled = true needs container.kind = \"hopper\" (here \"{}\"): the arch is "
                             "found about the analytic hopper's outlet",
                             kind));
  return s;
}

}  // namespace hopperdem::io
