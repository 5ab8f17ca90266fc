// The registry of every scenario setting: key path, type, unit, meaning, default, the
// allowed values and where the value goes in Settings (`into`; a setting composed with others
// has none and is built in scenario.cpp's build_settings). Defaults are the paper's Table 1 (Langston, Tüzün & Heyes 1995) and the
// conventions of SPEC.md; where 2D and 3D differ, both are given.
#include <fmt/format.h>

#include <algorithm>
#include <stdexcept>
#include <type_traits>

#include "hopperdem/session/scenario.hpp"

namespace hopperdem::io {

namespace {

constexpr double kInf = 1e300;
using List = std::vector<double>;

SettingSpec integer(std::string key, std::int64_t d2, std::int64_t d3, double lo, double hi,
                    std::string unit, std::string meaning) {
  return {std::move(key), ValueKind::integer, std::move(unit), std::move(meaning), d2, d3, lo, hi, true, true, {}, {}};
}
SettingSpec real(std::string key, double d2, double d3, double lo, bool lo_in, double hi,
                 bool hi_in, std::string unit, std::string meaning) {
  return {
      std::move(key), ValueKind::real, std::move(unit), std::move(meaning), d2, d3, lo, hi, lo_in,
      hi_in, {}, {}};
}
SettingSpec positive(std::string key, double d2, double d3, std::string unit, std::string meaning) {
  return real(std::move(key), d2, d3, 0.0, false, kInf, true, std::move(unit), std::move(meaning));
}
SettingSpec non_negative(std::string key, double d2, double d3, std::string unit,
                         std::string meaning) {
  return real(std::move(key), d2, d3, 0.0, true, kInf, true, std::move(unit), std::move(meaning));
}
SettingSpec choice(std::string key, std::string d, std::vector<std::string> choices,
                   std::string meaning) {
  return {std::move(key), ValueKind::text, "", std::move(meaning), d, d, -kInf, kInf, true, true, std::move(choices), {}};
}
SettingSpec text(std::string key, std::string d, std::string meaning) {
  return {std::move(key), ValueKind::text, "", std::move(meaning), d, d, -kInf, kInf, true, true, {}, {}};
}
SettingSpec boolean(std::string key, bool d, std::string meaning) {
  return {std::move(key), ValueKind::boolean, "", std::move(meaning), d, d, -kInf, kInf, true, true, {}, {}};
}
SettingSpec list(std::string key, List d2, List d3, std::string unit, std::string meaning) {
  return {std::move(key),     ValueKind::real_list, std::move(unit),
          std::move(meaning), std::move(d2),        std::move(d3), -kInf, kInf, true, true, {}, {}};
}

// A value into its field, converted to the field's type.
template <class Field>
void assign_value(Field& field, const SettingValue& value) {
  if constexpr (std::is_same_v<Field, bool> || std::is_same_v<Field, std::string> ||
                std::is_same_v<Field, std::vector<double>>)
    field = std::get<Field>(value);
  else if constexpr (std::is_integral_v<Field>)
    field = static_cast<Field>(std::get<std::int64_t>(value));
  else
    field = std::get<double>(value);
}
// The setting's value goes to the field at `path`, a chain of members from Settings
// (&Settings::fill, &FillSettings::rate).
template <class... Path>
SettingSpec into(SettingSpec spec, Path... path) {
  spec.assign = [path...](Settings& s, const SettingValue& value) { assign_value((s.*....*path), value); };
  return spec;
}
// A choice's k-th allowed word sets the field at `path` to values[k].
template <class Value, class... Path>
SettingSpec into_choice(SettingSpec spec, std::vector<Value> values, Path... path) {
  if (values.size() != spec.choices.size()) throw std::logic_error("registry: " + spec.key + " maps its choices wrong");
  spec.assign = [choices = spec.choices, values, path...](Settings& s, const SettingValue& value) {
    const auto chosen = std::find(choices.begin(), choices.end(), std::get<std::string>(value));
    (s.*....*path) = values.at(static_cast<std::size_t>(chosen - choices.begin()));
  };
  return spec;
}

std::vector<SettingSpec> make_registry() {
  return {
      into(integer("simulation.dimension", 3, 3, 2, 3, "", "2 for discs, 3 for spheres"), &Settings::dimension),
      into(integer("simulation.seed", 1, 1, 0, 9.2e18, "",
              "seed of the random generator (insertion, velocities, sizes)"), &Settings::seed),
      into(list("simulation.gravity", {}, {}, "g",
           "gravity vector (2 or 3 components); empty: g = 1 along -y (2D) or -z (3D)"), &Settings::gravity),
      into(integer("simulation.threads", 0, 0, 0, 1024, "",
              "OpenMP threads; 0 = OMP_NUM_THREADS where set, else every core. Results are the same bytes on any count"), &Settings::threads),
      into(boolean("simulation.vector_pass", true,
              "particle-particle forces a SIMD vector of contacts at a time (AVX-512, AVX2, ... chosen at run time); "
              "the results are the same to the last bit as with false, one contact at a time (the reference)"), &Settings::vector_pass),
      into_choice<Precision>(choice("simulation.precision", "double", {"double", "mixed"},
             "the particle-particle contacts' arithmetic: double throughout, or mixed: each pair's separation in "
             "double, its contact (forces, stiffness, dashpots, friction, rolling, cohesion) in float on twice the "
             "SIMD lanes, the histories stored and the forces summed in double; faster, judged by statistics against "
             "double runs (docs/validation.md), the same bytes on any thread count. Walls stay double"),
             {Precision::full_double, Precision::mixed}, &Settings::precision),
      into(positive("simulation.max_speed", 100, 100, "sqrt(g sigma)",
               "a particle faster than this stops the run with a diagnosis (blow-up guard)"), &Settings::max_speed),

      into(integer("particles.count", 2000, 8000, 1, 2e9, "",
              "N, particles to insert (fill.method = file: taken from the file)"), &Settings::count),
      choice("particles.distribution", "uniform", {"uniform", "discrete", "lognormal"},
             "diameters: uniform in [(1 - delta) sigma, sigma] (SPEC), a discrete mixture of species "
             "(particles.sizes, particles.fractions), or a lognormal (particles.median, particles.spread, "
             "particles.size_min); sigma is the largest diameter"),
      real("particles.polydispersity", 0.1, 0.1, 0.0, true, 1.0, false, "",
           "delta: diameters uniform in [(1 - delta) sigma, sigma]"),
      list("particles.sizes", {}, {}, "sigma", "discrete: each species' diameter, in (0, 1]"),
      list("particles.fractions", {}, {}, "", "discrete: each species' share (normalised), by particles.fractions_by"),
      choice("particles.fractions_by", "number", {"number", "mass"}, "discrete: the fractions count particles or mass"),
      real("particles.median", 0.8, 0.8, 0.0, false, 1.0, true, "sigma", "lognormal: the median diameter"),
      real("particles.spread", 1.15, 1.15, 1.0, false, 10.0, true, "",
           "lognormal: the geometric standard deviation (exp of the log-diameters' standard deviation)"),
      real("particles.size_min", 0.5, 0.5, 0.0, false, 1.0, false, "sigma",
           "lognormal: diameters below this are drawn again (and above sigma)"),
      text("particles.file", "",
           "CSV of initial particles for fill.method = \"file\" "
           "(id,x,y[,z],vx,vy[,vz],omega|wx,wy,wz,diameter); "
           "relative to the scenario file"),

      into_choice<ContainerKind>(choice("container.kind", "hopper", {"hopper", "box", "mesh"},
             "a hopper (SPEC section 5), a plain rectangular box, or triangulated surfaces (3D): a built-in "
             "mesh.shape and/or STL files ([[mesh.surfaces]])"), {ContainerKind::hopper, ContainerKind::box, ContainerKind::mesh}, &Settings::container),
      into(boolean("periodic.x", false,
                   "the container wraps along x (a box or a mesh; not a hopper): particles leaving one side enter the "
                   "other and touch across it; the period is the walls' extent along x, and walls lying in the "
                   "boundary planes (a box's side walls) are taken away"),
           &Settings::periodic, &PeriodicAxes::x),
      into(boolean("periodic.y", false,
                   "the container wraps along y (3D): as periodic.x (a wedge's flat ends go: a slot of periodic depth)"),
           &Settings::periodic, &PeriodicAxes::y),
      choice("mesh.shape", "none", {"none", "cone", "pyramid", "wedge", "insert", "eccentric", "drum"},
             "built-in mesh walls from hopper.diameter, orifice, half_angle and height: cone (the paper's "
             "hopper), pyramid (square bin and orifice), wedge (plane flow, flat end walls \"ends\", "
             "mesh.depth deep), insert (the cone with an inverted cone \"insert\" above the orifice), "
             "eccentric (flat bottom, orifice off the axis); each with a gate over the orifice; or drum (a "
             "closed cylinder of diameter hopper.diameter and length mesh.depth along y, its axis at height D/2: "
             "surfaces \"drum\" and \"ends\", turned by [mesh.motions.drum])"),
      integer("mesh.segments", 64, 64, 8, 100000, "", "corners of each circle of a built-in mesh.shape"),
      positive("mesh.cell", 2, 2, "sigma", "built-in mesh.shape: the triangles' sides, about"),
      positive("mesh.depth", 10, 10, "sigma", "mesh.shape = wedge or drum: extent along y between the end walls"),
      non_negative("mesh.insert_diameter", 0, 0, "sigma", "mesh.shape = insert: its base's diameter; 0 = D/2"),
      non_negative("mesh.insert_height", 0, 0, "sigma",
                   "mesh.shape = insert: height of its base above the outlet; 0 = the top of the cone"),
      real("mesh.insert_angle", 30, 30, 0.0, false, 90.0, false, "degree",
           "mesh.shape = insert: half-angle of its cone from the vertical"),
      real("mesh.eccentricity", 0, 0, -kInf, true, kInf, true, "sigma",
           "mesh.shape = eccentric: offset of the orifice centre from the axis, along x"),
      into(non_negative("mesh.gate_speed", 0, 0, "sqrt(g sigma)",
                   "a mesh's gate slides out at time.open at this speed along mesh.gate_direction, and is gone "
                   "once it has moved its own width; 0: removed at once"), &Settings::gate_speed),
      list("mesh.gate_direction", {1, 0, 0}, {1, 0, 0}, "", "the direction the gate slides (normalised)"),
      into(real("mesh.feature_angle", 15, 15, 0.0, true, 90.0, false, "degrees",
           "mesh edges folded by less than this are smooth: a sphere touching both faces there (with normals "
           "closer than this) touches once"), &Settings::feature_angle),
      into(positive("hopper.diameter", 17, 14, "sigma",
               "D, width (2D) or diameter (3D) of the vertical section"), &Settings::hopper, &HopperShape::diameter),
      into(positive("hopper.orifice", 10, 9, "sigma",
               "B, orifice slot width (2D) or diameter (3D), at height 0"), &Settings::hopper, &HopperShape::orifice),
      into(real("hopper.half_angle", 90, 90, 0.0, false, 90.0, true, "degree",
           "alpha, half-angle of the converging section from the vertical; 90 = flat bottom "
           "(funnel flow)"), &Settings::hopper, &HopperShape::half_angle),
      into(positive("hopper.height", 115, 50, "sigma",
               "height of the top of the vertical walls above the outlet"), &Settings::hopper, &HopperShape::height),
      into(positive("box.width", 10, 10, "sigma", "box extent along x (centred on x = 0)"), &Settings::box, &BoxShape::width),
      into(positive("box.depth", 10, 10, "sigma", "box extent along y, 3D only (centred on y = 0)"), &Settings::box, &BoxShape::depth),
      into(positive("box.height", 10, 10, "sigma", "box wall height above the floor at height 0"), &Settings::box, &BoxShape::height),

      choice(
          "contact.law", "ci", {"hertz", "ci", "hooke"},
          "elastic normal force: Hertz (eq. 1), continuous inverse power (eq. 2), Hooke (eq. 3)"),
      into_choice<TangentialModel>(choice("contact.tangential", "mindlin", {"mindlin", "linear"},
             "tangential force: the Mindlin-type curve with memory (SPEC section 3.3, eq. 10), or a linear spring "
             "F_t = -k_t delta_t - gamma_t v_t capped at mu F_n, delta_t reset on sliding (Cundall-Strack; LAMMPS "
             "gran/hooke/history, LIGGGHTS tangential history)"), {MindlinTangential{}, LinearTangential{}}, &Settings::tangential),
      into(non_negative("contact.tangential_stiffness", 0, 0, "mg/sigma",
                   "k_t of contact.tangential = linear, particle-particle; 0: 2/7 of the contact's normal stiffness "
                   "k_N (LAMMPS's NULL; for Hooke 2/7 k)"), &Settings::particle_pair, &MaterialPair::tangential_stiffness),
      into(non_negative("contact.wall_tangential_stiffness", 0, 0, "mg/sigma",
                   "k_t of contact.tangential = linear, particle-wall; 0: 2/7 of the contact's k_N"), &Settings::wall_pair, &MaterialPair::tangential_stiffness),
      into(non_negative("contact.friction", 0.6, 0.6, "",
                   "mu, particle-particle coefficient of friction"), &Settings::particle_pair, &MaterialPair::friction),
      into(non_negative("contact.wall_friction", 0.3, 0.3, "",
                   "mu_w, particle-wall coefficient of friction"), &Settings::wall_pair, &MaterialPair::friction),
      into(positive("contact.displacement_ratio", 0.73, 0.73, "",
               "delta_R particle-particle: gross sliding at |delta_t| = delta_R delta_n (eq. 13)"), &Settings::particle_pair, &MaterialPair::displacement_ratio),
      into(positive("contact.wall_displacement_ratio", 0.37, 0.37, "", "delta_R particle-wall"), &Settings::wall_pair, &MaterialPair::displacement_ratio),
      into(non_negative("contact.normal_damping", 0.5, 0.5, "",
                   "c_n, normal damping as a fraction of critical (eq. 9)"), &Settings::particle_pair, &MaterialPair::normal_damping),
      into(non_negative("contact.tangential_damping", 0.5, 0.5, "",
                   "c_t, tangential damping fraction (eq. 11)"), &Settings::particle_pair, &MaterialPair::tangential_damping),
      into(non_negative("contact.wall_normal_damping", 0.5, 0.5, "", "c_n for particle-wall contacts"), &Settings::wall_pair, &MaterialPair::normal_damping),
      into(non_negative("contact.wall_tangential_damping", 0.5, 0.5, "",
                   "c_t for particle-wall contacts"), &Settings::wall_pair, &MaterialPair::tangential_damping),
      into_choice<RollingModel>(choice("contact.rolling", "none", {"none", "constant", "epsd"},
             "rolling resistance, a torque against the contact's relative rolling, at most mu_r R_r F_n (R_r: R* of "
             "a pair, the radius on a wall; F_n as contact.coulomb_cap): none (the paper's contact), constant "
             "(Ai et al. 2011 model A: the constant torque, stopping but never reversing the rolling in a step), "
             "or epsd (model C, LIGGGHTS epsd: a spring k_r with a dashpot, the spring capped at the limit; its "
             "torque is a contact history like delta_t)"), {NoRolling{}, ConstantRolling{}, EpsdRolling{}}, &Settings::rolling),
      into(non_negative("contact.rolling_friction", 0, 0, "",
                   "mu_r, particle-particle coefficient of rolling friction (of contact.rolling)"), &Settings::particle_pair, &MaterialPair::rolling_friction),
      into(non_negative("contact.wall_rolling_friction", 0, 0, "",
                   "mu_r for particle-wall contacts"), &Settings::wall_pair, &MaterialPair::rolling_friction),
      into(non_negative("contact.rolling_stiffness", 0, 0, "mg sigma",
                   "k_r of contact.rolling = epsd, particle-particle, torque per radian; 0: 2.25 mu_r^2 R_r^2 k_N "
                   "(Iwashita & Oda 1998, Ai et al. 2011)"), &Settings::particle_pair, &MaterialPair::rolling_stiffness),
      into(non_negative("contact.wall_rolling_stiffness", 0, 0, "mg sigma",
                   "k_r of contact.rolling = epsd, particle-wall; 0: 2.25 mu_r^2 R_r^2 k_N"), &Settings::wall_pair, &MaterialPair::rolling_stiffness),
      into(non_negative("contact.rolling_damping", 0.3, 0.3, "",
                   "eta_r of contact.rolling = epsd, particle-particle: C_r = 2 eta_r sqrt(I_r k_r), I_r about the "
                   "contact point (0.3: Ai et al. 2011); off while the spring is at its limit"), &Settings::particle_pair, &MaterialPair::rolling_damping),
      into(non_negative("contact.wall_rolling_damping", 0.3, 0.3, "",
                   "eta_r of contact.rolling = epsd, particle-wall"), &Settings::wall_pair, &MaterialPair::rolling_damping),
      into_choice<CohesionModel>(choice("contact.cohesion", "none", {"none", "jkr", "liquid_bridge"},
             "cohesion, an attraction that forms on touch and holds beyond it until its rupture (a bond kept per "
             "contact like delta_t): none (the paper's contact), jkr (Johnson-Kendall-Roberts with the Hertz law's "
             "E* and R*, work of adhesion Gamma: pull-off force 3/2 pi Gamma R*, broken at delta_c = -3 a_c^2/R*), "
             "or liquid_bridge (a pendular bridge of volume V, surface tension gamma and contact angle theta beside "
             "any normal law: F = 2 pi R gamma cos(theta)/(1 + 1.05 S + 2.5 S^2), S = s sqrt(R/V), R = 2R*, s the gap "
             "beyond the cut-off (Willett et al. 2000), ruptured at s_c = (1 + theta/2) V^(1/3) (Lian et al. "
             "1993)); while bonded, friction and rolling resistance are taken against the solid contact's "
             "compressive force"), {NoCohesion{}, JkrCohesion{}, LiquidBridge{}}, &Settings::cohesion),
      into(non_negative("contact.surface_energy", 0, 0, "mg/sigma",
                   "Gamma of contact.cohesion = jkr, particle-particle: the work of adhesion per unit area"), &Settings::particle_pair, &MaterialPair::surface_energy),
      into(non_negative("contact.wall_surface_energy", 0, 0, "mg/sigma",
                   "Gamma for particle-wall contacts (pull-off 3/2 pi Gamma R*, R* as contact.wall_model has it)"), &Settings::wall_pair, &MaterialPair::surface_energy),
      into(non_negative("contact.bridge_volume", 0, 0, "sigma^3",
                   "V of contact.cohesion = liquid_bridge, particle-particle: each bridge's liquid"), &Settings::particle_pair, &MaterialPair::bridge_volume),
      into(non_negative("contact.wall_bridge_volume", 0, 0, "sigma^3",
                   "V for particle-wall bridges (the mirror wall model's: the bridge to the mirror image)"), &Settings::wall_pair, &MaterialPair::bridge_volume),
      into(non_negative("contact.surface_tension", 0, 0, "mg/sigma",
                   "gamma of contact.cohesion = liquid_bridge, particle-particle"), &Settings::particle_pair, &MaterialPair::surface_tension),
      into(non_negative("contact.wall_surface_tension", 0, 0, "mg/sigma",
                   "gamma for particle-wall bridges"), &Settings::wall_pair, &MaterialPair::surface_tension),
      into(real("contact.contact_angle", 0, 0, 0.0, true, 90.0, false, "degree",
                "theta of contact.cohesion = liquid_bridge, particle-particle: the liquid's wetting angle"), &Settings::particle_pair, &MaterialPair::contact_angle),
      into(real("contact.wall_contact_angle", 0, 0, 0.0, true, 90.0, false, "degree",
                "theta for particle-wall bridges"), &Settings::wall_pair, &MaterialPair::contact_angle),
      into_choice<DampingModel>(choice("contact.damping_model", "critical_fraction", {"critical_fraction", "absolute", "mass_proportional"},
             "convention: damping coefficients are fractions of critical damping, gamma = 2c sqrt(m_eff k) (SPEC), "
             "absolute, gamma = c, or per unit mass, gamma = c m_eff (LAMMPS's and LIGGGHTS's gamma_n, gamma_t)"), {DampingModel::critical_fraction, DampingModel::absolute, DampingModel::mass_proportional}, &Settings::conventions, &ContactConventions::damping),
      into_choice<DampingSlope>(choice("contact.tangential_damping_slope", "initial", {"initial", "current"},
             "convention: the tangential dashpot uses the Mindlin curve's initial slope k_T0 = 3 mu F_N/(2 "
             "delta_max) (SPEC) or its current slope"), {DampingSlope::initial, DampingSlope::current}, &Settings::conventions, &ContactConventions::tangential_slope),
      into_choice<CoulombCap>(choice("contact.coulomb_cap", "total", {"total", "elastic"},
             "convention: |F_t| <= mu F_n with the damped normal force (SPEC) or <= mu F_N, the elastic part"), {CoulombCap::total, CoulombCap::elastic}, &Settings::conventions, &ContactConventions::coulomb_cap),
      into_choice<LeverArm>(choice("contact.lever_arm", "diameter_ratio", {"diameter_ratio", "radius"},
             "convention: the contact point divides the centre line in the ratio of the diameters (wall: at h) "
             "(SPEC), or lies at the particle radius"), {LeverArm::diameter_ratio, LeverArm::radius}, &Settings::conventions, &ContactConventions::lever_arm),
      into_choice<WallModel>(choice("contact.wall_model", "mirror", {"mirror", "plane"},
             "convention: a wall acts as a mirror-image particle, r = 2h, sigma_ij = d (SPEC), or as a true "
             "sphere/disc-plane contact, r = h, sigma_ij = d/2"), {WallModel::mirror, WallModel::plane}, &Settings::conventions, &ContactConventions::wall),
      into(boolean("contact.no_attraction", true, "convention: the total normal force is never attractive (SPEC)"), &Settings::conventions, &ContactConventions::no_attraction),
      into(boolean("contact.damping_limit", true,
              "convention: dashpots are limited to m_eff/time.step, the stable explicit limit (SPEC); the count "
              "is in summary.json"), &Settings::conventions, &ContactConventions::limit_damping),
      positive("contact.hertz.modulus", 50000, 50000, "mg/sigma^2",
               "E*, Hertz reduced modulus (eq. 1)"),
      positive("contact.ci.exponent", 36, 36, "",
               "n, continuous-interaction index (eq. 2): 36, 72, 144 in the paper"),
      choice("contact.ci.cutoff", "separation", {"separation", "force"},
             "continuous-interaction cut-off: at a separation ratio or where the force falls to a "
             "value"),
      real("contact.ci.cutoff_separation", 1.2, 1.2, 1.0, false, 3.0, true, "sigma_ij",
           "sigma_c/sigma_ij for contact.ci.cutoff = separation"),
      real("contact.ci.cutoff_force", 0.1, 0.1, 0.0, false, 1.0, false, "mg",
           "F_N at the cut-off for contact.ci.cutoff = force"),
      positive("contact.hooke.stiffness", 500, 500, "mg/sigma", "k, Hooke spring constant (eq. 3)"),

      into(positive("time.step", 0.001, 0.001, "sqrt(sigma/g)", "Delta t, the integration time step"), &Settings::step),
      into(non_negative("time.open", 150, 50, "sqrt(sigma/g)",
                   "t_open, when the gate is removed (from the start of filling)"), &Settings::open),
      into(positive("time.stop", 200, 75, "sqrt(sigma/g)", "t_stop, end of the run"), &Settings::stop),
      into(real("time.stability_factor", 0.3, 0.3, 0.0, false, 2.0, true, "",
           "time.step must not exceed this times sqrt(m_eff/k_max) for the stiffest contact the "
           "run can reach"), &Settings::stability_factor),
      into(positive("time.design_load", 200, 200, "mg",
               "largest static contact load the time-step check allows for (the paper's loads "
               "reach ~200 mg)"), &Settings::design_load),

      into_choice<FillMethod>(choice("fill.method", "gradual", {"gradual", "lattice", "file"},
             "gradual filling (the paper's method), en-masse lattice release, or particles.file"), {FillMethod::gradual, FillMethod::lattice, FillMethod::file}, &Settings::fill, &FillSettings::method),
      into_choice<SlabPlacement>(choice("fill.slab", "surface", {"surface", "top"},
             "convention: the insertion slab follows the free surface (SPEC) or stays at the hopper top"), {SlabPlacement::surface, SlabPlacement::top}, &Settings::fill, &FillSettings::slab),
      into(positive("fill.rate", 20, 200, "particles per sqrt(sigma/g)",
               "insertion rate of gradual filling"), &Settings::fill, &FillSettings::rate),
      into(positive("fill.interval", 0.5, 0.25, "sqrt(sigma/g)", "time between insertion bursts"), &Settings::fill, &FillSettings::interval),
      into(non_negative("fill.gap", 1, 1, "sigma",
                   "insertion slab bottom above the bed top (the slab follows the surface)"), &Settings::fill, &FillSettings::gap),
      into(positive("fill.thickness", 3, 4, "sigma", "insertion slab thickness"), &Settings::fill, &FillSettings::thickness),
      into(non_negative("fill.random_speed", 0.3, 0.3, "sqrt(g sigma)",
                   "granular temperature: each velocity component uniform in [-s, s] at insertion"), &Settings::fill, &FillSettings::random_speed),
      into(non_negative("fill.initial_speed", 2, 4, "sqrt(g sigma)",
                   "downward speed given at insertion (a feed stream); the flux a slab can take is about its "
                   "density times the fall speed, so high fill rates need it"), &Settings::fill, &FillSettings::initial_speed),
      into(integer("fill.max_tries", 50, 50, 1, 1e6, "",
              "placement attempts per particle before it is put off"), &Settings::fill, &FillSettings::max_tries),
      into(boolean("fill.feed", false,
              "keep filling after time.open: bursts go on at fill.rate, topping the hopper up to particles.count "
              "inside (a continuously fed hopper at a constant level)"), &Settings::fill, &FillSettings::feed),
      into(non_negative("fill.feed_width", 0, 0, "sigma",
                   "a central feed: particles are inserted within this width about the axis (in 3D a disc of "
                   "this diameter in the analytic hopper, a square of this side in a box or a mesh), pouring a heap; 0 = across the whole cross-section (SPEC). In a box, the "
                   "heap's angle of repose goes to summary.json (examples/repose/)"), &Settings::fill, &FillSettings::feed_width),
      into(positive("fill.bed_speed", 0.5, 0.5, "sqrt(g sigma)",
               "particles slower than this form the bed whose top the slab follows (and a heap's surface, "
               "for its angle of repose)"), &Settings::fill, &FillSettings::bed_speed),
      into(positive("fill.lattice_spacing", 1.25, 1.25, "sigma",
               "lattice constant of the en-masse release"), &Settings::fill, &FillSettings::lattice_spacing),
      into(non_negative("fill.lattice_bottom", 20, 10, "sigma", "height of the lowest lattice layer"), &Settings::fill, &FillSettings::lattice_bottom),

      into(positive("discharge.removal_depth", 3, 3, "sigma",
               "particles are removed this far below the outlet plane"), &Settings::removal_depth),
      into(non_negative(
          "discharge.rate_skip", 2, 2, "sqrt(sigma/g)",
          "the mean-rate window starts this long after t_open (skips the opening transient)"), &Settings::rate_skip),
      into(real("discharge.rate_end_fraction", 0.85, 0.85, 0.0, false, 1.0, true, "",
           "the mean-rate window ends when this fraction of the mass inside at t_open has left (or "
           "at t_stop)"), &Settings::rate_end_fraction),
      into(boolean("discharge.stop_on_arch", true,
              "end the run once the flow has arrested over an arch (clogging.quiet_time, clogging.kinetic_energy, "
              "the opening spanned; clogging disabled, analytic hoppers): the arch goes to summary.json"), &Settings::stop_on_arch),

      into(positive("measure.wall_element", 2, 2, "sigma", "length of a wall element along the wall (SPEC section 6)"), &Settings::wall_element),
      into(list("measure.static_window", {-2, 0}, {-2, 0}, "sqrt(sigma/g)",
           "[start, end] of the static wall-stress window, relative to time.open"), &Settings::static_window),
      into(list("measure.dynamic_window", {1, 3}, {1, 3}, "sqrt(sigma/g)",
           "[start, end] of the dynamic (discharging) wall-stress window, relative to time.open"), &Settings::dynamic_window),
      into(positive("measure.slice_thickness", 2, 2, "sigma", "thickness of the horizontal slices (load per slice, Fig. 11)"), &Settings::slice_thickness),
      into(positive("measure.region_lateral", 5, 4, "sigma",
               "packing and delta_t histogram region: lateral distance from the axis up to this"), &Settings::region_lateral),
      into(non_negative("measure.region_bottom", 2, 2, "sigma", "packing region: lowest height"), &Settings::region_bottom),
      into(positive("measure.region_top", 10, 9, "sigma", "packing region: highest height"), &Settings::region_top),
      into(non_negative("measure.drum_settle", 0.25, 0.25, "turns",
                        "a rotating drum (mesh.shape = drum, its surface \"drum\" rotating): the dynamic angle of "
                        "repose is sampled from this many turns after the rotation's ramp ends (the bed's settling "
                        "at full speed)"), &Settings::drum_settle),
      into(positive("measure.drum_interval", 0.01, 0.01, "turns",
                    "a rotating drum: the turns between samples of its angle of repose (summary.json drum)"),
           &Settings::drum_interval),
      into(boolean("fields.enabled", true,
              "coarse-grained fields (density, velocity, stresses) over the static and dynamic windows: "
              "fields_static.vti, fields_dynamic.vti and the flow pattern in summary.json"), &Settings::fields, &FieldSettings::enabled),
      into(positive("fields.width", 0.5, 0.5, "sigma", "the Gaussian kernel's standard deviation w"), &Settings::fields, &FieldSettings::width),
      into(real("fields.cutoff", 3, 3, 1.0, true, 10.0, true, "widths", "the kernel is cut off this many widths out"), &Settings::fields, &FieldSettings::cutoff),
      into(positive("fields.spacing", 0.5, 0.5, "sigma", "pixel size of the field maps"), &Settings::fields, &FieldSettings::spacing),
      into(positive("fields.interval", 0.25, 0.25, "sqrt(sigma/g)", "time between the snapshots a window averages"), &Settings::fields, &FieldSettings::interval),
      into_choice<FieldGrid>(choice("fields.grid", "automatic", {"automatic", "axisymmetric", "plane", "slice"},
             "the map: r-z averaged about the axis (3D hopper, cone, insert), the x-y plane (2D), or the x-z "
             "slice through the middle (other 3D shapes); automatic picks by container"), {FieldGrid::automatic, FieldGrid::axisymmetric, FieldGrid::plane, FieldGrid::slice}, &Settings::fields, &FieldSettings::grid),
      into(real("fields.stagnant_fraction", 0.05, 0.05, 0.0, false, 1.0, false, "",
           "the dynamic window's stagnant zone: mean speed below this fraction of the outlet's"), &Settings::fields, &FieldSettings::stagnant_fraction),
      into(real("fields.internal_friction_angle", 0, 0, 0.0, true, 90.0, false, "degree",
           "delta for Jenike's mass-flow boundary; 0 = measured: the 90th percentile of the flowing bed's mobilised "
           "friction (s1 - s3)/(s1 + s3) = sin delta, away from walls and outlet"), &Settings::fields, &FieldSettings::internal_friction_angle),
      into(real("chute.angle", 0, 0, 0.0, true, 90.0, false, "degree",
                "theta, an inclined chute's slope: gravity g (sin theta, 0, -cos theta) (2D: (sin theta, -cos theta)), "
                "down the slope along +x, in a box periodic along x; its flow's profiles through the depth over "
                "[time.open, time.stop] go to summary.json (examples/chute/); 0 = no chute"),
           &Settings::chute, &ChuteSettings::angle),
      into_choice<ChuteBase>(choice("chute.base", "flat", {"flat", "rough"},
                                    "a chute's floor: the box's flat floor, or rough: covered with fixed particles "
                                    "of chute.base_diameter on a square lattice that tiles the period, each at a "
                                    "random height above the floor (up to chute.base_roughness diameters)"),
                             {ChuteBase::flat, ChuteBase::rough}, &Settings::chute, &ChuteSettings::base),
      into(positive("chute.base_diameter", 1, 1, "sigma", "chute.base = \"rough\": the fixed particles' diameter"),
           &Settings::chute, &ChuteSettings::base_diameter),
      into(real("chute.base_roughness", 0.5, 0.5, 0.0, true, 1.0, true, "",
                "chute.base = \"rough\": the fixed particles' heights above touching the floor, uniform in [0, this] "
                "diameters"),
           &Settings::chute, &ChuteSettings::base_roughness),
      into(positive("chute.profile_bin", 0.5, 0.5, "sigma", "a chute's profiles: the bins' thickness through the depth"),
           &Settings::chute, &ChuteSettings::profile_bin),
      into(positive("chute.profile_interval", 0.05, 0.05, "sqrt(sigma/g)",
                    "a chute's profiles: time between the samples averaged over [time.open, time.stop]"),
           &Settings::chute, &ChuteSettings::profile_interval),
      into(boolean("clogging.enabled", false,
              "detect clogs in discharge, move each arch's particles to the top of the bed and go on; the avalanche "
              "sizes (particles between clogs) go to clogs.csv and summary.json (analytic hoppers)"), &Settings::clogging, &ClogSettings::enabled),
      into(positive("clogging.quiet_time", 1, 1, "sqrt(sigma/g)", "a clog: no particle discharged for this long ..."), &Settings::clogging, &ClogSettings::quiet_time),
      into(positive("clogging.kinetic_energy", 0.01, 0.01, "mg sigma",
               "... the bed's mean kinetic energy per particle below this ..."), &Settings::clogging, &ClogSettings::kinetic_energy),
      into(non_negative("clogging.arch_margin", 1, 1, "sigma",
                   "... and particles over the opening that span it (no gap of a diameter sigma seen from above); "
                   "the arch's region, moved to the top of the bed to restart the flow: within this of the opening's "
                   "edge and below hopper.orifice plus this"), &Settings::clogging, &ClogSettings::arch_margin),
      into(integer("clogging.clogs", 0, 0, 0, 1e9, "", "end the run after this many clogs; 0 = at time.stop"), &Settings::clogging, &ClogSettings::clogs),
      into(positive("theory.beverloo_coefficient", 1.03, 0.58, "",
               "C of Beverloo's law; 3D 0.58 (PHYSICS section 1); 2D 1.03, the value behind the paper's own "
               "2D prediction (W = 28 at solid fraction 0.83, k = 1.4)"), &Settings::beverloo_coefficient),
      into(non_negative("theory.beverloo_k", 1.4, 1.4, "", "k of Beverloo's law (B - k d)"), &Settings::beverloo_k),
      into(real("theory.rose_tanaka_beta", 45, 45, 0.0, false, 90.0, false, "degree",
           "beta, the stagnant-zone angle of the Rose & Tanaka correction"), &Settings::rose_tanaka_beta),

      into(integer("neighbor.sort_interval", 20, 20, 0, 1e9, "",
              "re-order the particles along the cell grid every this many list rebuilds (cache locality); 0 = never"), &Settings::sort_interval),
      into(positive("neighbor.skin", 0.3, 0.3, "sigma",
               "Verlet-list skin; lists are rebuilt when a particle moves skin/2"), &Settings::skin),
      into(real("parallel.rebalance_threshold", 1.1, 1.1, 1.0, true, 1e9, true, "",
           "under mpirun: the ranks' slabs are re-cut at a list rebuild once the largest work of a rank (its "
           "particles and their contact-list entries) exceeds the mean by this factor"), &Settings::rebalance_threshold),

      into(positive("output.timeseries_interval", 0.1, 0.1, "sqrt(sigma/g)",
               "time between rows of timeseries.csv"), &Settings::timeseries_interval),
      into(list("output.snapshot_times", {}, {}, "sqrt(sigma/g)", "extra snapshot times"), &Settings::snapshot_times),
      into(non_negative("output.snapshot_interval", 10, 5, "sqrt(sigma/g)",
                   "time between snapshots; 0 = only the listed times"), &Settings::snapshot_interval),
      into(boolean("output.snapshot_csv", true, "also write each snapshot as CSV (readable by fill.method = file)"), &Settings::snapshot_csv),
      into(boolean("output.contact_csv", true,
              "with each CSV snapshot, its contacts: point, F_N, |F_t|, delta_t and delta_t/delta_max"), &Settings::contact_csv),
      into(positive("output.progress_interval", 0.5, 0.5, "s (wall clock)",
               "time between progress-line updates on a terminal"), &Settings::progress_interval),
      choice("units.system", "reduced", {"reduced", "SI"},
             "the units the scenario's numbers are written in: reduced (SPEC section 1: sigma the largest diameter, "
             "m the mass of a sphere of diameter sigma, g), or SI (m, kg, s; each key's unit below read as its SI "
             "unit: sigma as m, sqrt(sigma/g) as s, mg as N, mg/sigma^2 as Pa, ...), resolved to reduced units with "
             "units.diameter, units.density and units.gravity (3D only)"),
      into(non_negative("units.diameter", 0, 0, "m",
                        "sigma in metres, the largest particle diameter (units.system = \"SI\"; given with reduced "
                        "units, it turns the outputs into SI beside them)"), &Settings::units, &PhysicalUnits::diameter),
      into(non_negative("units.density", 0, 0, "kg/m^3", "the particles' density"), &Settings::units, &PhysicalUnits::density),
      into(positive("units.gravity", 9.81, 9.81, "m/s^2", "g"), &Settings::units, &PhysicalUnits::gravity),
  };
}

}  // namespace

const std::vector<SettingSpec>& setting_registry() {
  static const std::vector<SettingSpec> registry = make_registry();
  return registry;
}

std::string SettingSpec::allowed() const {
  auto number = [](double v) { return fmt::format("{}", v); };
  switch (kind) {
    case ValueKind::boolean: return "true or false";
    case ValueKind::real_list: return "an array of numbers";
    case ValueKind::text: {
      if (choices.empty()) return "a string";
      std::string s = "one of: ";
      for (std::size_t k = 0; k < choices.size(); ++k) s += (k ? ", " : "") + choices[k];
      return s;
    }
    case ValueKind::integer:
    case ValueKind::real: {
      const char* type = kind == ValueKind::integer ? "an integer" : "a number";
      const bool has_lo = minimum > -kInf, has_hi = maximum < kInf;
      if (has_lo && has_hi)
        return fmt::format("{} in {}{}, {}{}", type, minimum_inclusive ? "[" : "(", number(minimum),
                           number(maximum), maximum_inclusive ? "]" : ")");
      if (has_lo)
        return fmt::format("{} {} {}", type, minimum_inclusive ? ">=" : ">", number(minimum));
      if (has_hi)
        return fmt::format("{} {} {}", type, maximum_inclusive ? "<=" : "<", number(maximum));
      return type;
    }
  }
  return "";
}

}  // namespace hopperdem::io
