#include "hopperdem/sim/time_step.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "hopperdem/contact/normal_laws.hpp"
#include "hopperdem/math/vec.hpp"

namespace hopperdem {

double lattice_top_height(const Settings& s) {
  const double width = s.container == ContainerKind::hopper ? s.hopper.diameter : s.box.width;
  const double per_layer = std::pow(std::max(1.0, std::floor(width / s.fill.lattice_spacing)), s.dimension - 1);
  return s.fill.lattice_bottom + s.fill.lattice_spacing * (s.count / per_layer + 2);
}

namespace {

// The epsd rolling spring's limit, stability_factor · √(I*/k_r), for the smallest particles'
// pair and on a wall at the stiffest contact's k_N; lowers `limit` where tighter and says so.
std::string rolling_spring_limit(const Settings& s, double smallest, double mass, double k_max, double& limit) {
  if (!std::holds_alternative<EpsdRolling>(s.rolling)) return {};
  const double kappa = s.dimension == 2 ? RollingInertia<2>::kCentre : RollingInertia<3>::kCentre;
  struct Case {
    const char* name;
    const MaterialPair& material;
    double radius, inertia;  // R_r and I* = κ q
  };
  const Case cases[] = {{"pair", s.particle_pair, 0.25 * smallest, kappa * 0.5 * mass * smallest * smallest},
                        {"wall", s.wall_pair, 0.5 * smallest, kappa * mass * smallest * smallest}};
  std::string said;
  for (const Case& c : cases) {
    const double stiffness = c.material.rolling_stiffness > 0.0
                                 ? c.material.rolling_stiffness
                                 : epsd_stiffness_factor(c.material) * c.radius * c.radius * k_max;
    if (stiffness <= 0.0) continue;
    const double own = s.stability_factor * std::sqrt(c.inertia / stiffness);
    said += fmt::format("rolling spring ({}): k_r = {:.4g}, I* = {:.4g}, limit {:.4g}{}; ", c.name, stiffness,
                        c.inertia, own, own < limit ? " (the tighter)" : "");
    limit = std::min(limit, own);
  }
  return said;
}

// The stiffness of a cohesion model's attraction where it is steepest on its bonded branch,
// for a contact of R* (in the separation r): the bridge's at touch, |dF/ds| = 1.05 F_max √(R/V);
// JKR's at the design load (the adhesion presses the contact beyond the law's own overlap),
// dF/dδ = (dF/da)/(dδ/da) from the closed forms in a. 0: none.
double attraction_stiffness(const Settings& s, const MaterialPair& m, double reduced_radius, double load) {
  if (std::holds_alternative<LiquidBridge>(s.cohesion) && m.bridge_volume > 0.0)
    return 1.05 * cohesion::bridge_force_at_touch(m, reduced_radius) * std::sqrt(2.0 * reduced_radius / m.bridge_volume);
  const HertzLaw* hertz = std::get_if<HertzLaw>(&s.law);
  if (!std::holds_alternative<JkrCohesion>(s.cohesion) || !hertz || m.surface_energy <= 0.0) return 0.0;
  const double e = hertz->modulus, r = reduced_radius, k8 = std::sqrt(8.0 * cohesion::kPi * m.surface_energy * e),
               c = std::sqrt(2.0 * cohesion::kPi * m.surface_energy / e);
  auto force = [&](double a) { return 4.0 * e * a * a * a / (3.0 * r) - k8 * a * std::sqrt(a); };
  // the contact radius at the load, by bisection above the zero-load radius
  // (a_0³ = 9πΓR*²/(2E*); JKR's a³ at load L is below (3R*/4E*)(2L + 6πΓR*), so below a_0 + 2∛(R*L/E*))
  double low = std::cbrt(4.5 * cohesion::kPi * m.surface_energy * r * r / e), high = low + 2.0 * std::cbrt(r * load / e);
  for (int k = 0; k < 200; ++k) {
    const double mid = 0.5 * (low + high);
    if (force(mid) < load) low = mid;
    else high = mid;
  }
  const double a = 0.5 * (low + high);
  return (4.0 * e * a * a / r - 1.5 * k8 * std::sqrt(a)) / (2.0 * a / r - 0.5 * c / std::sqrt(a));
}

// A cohesion model's limit, stability_factor · √(m_eff/k) with k its attraction's stiffness
// (attraction_stiffness), for the smallest particles' pair and on a wall; lowers `limit`
// where tighter and says so.
std::string attraction_limit(const Settings& s, double smallest, double mass, double& limit) {
  if (std::holds_alternative<NoCohesion>(s.cohesion)) return {};
  const bool mirror = s.conventions.wall == WallModel::mirror;
  struct Case {
    const char* name;
    const MaterialPair& material;
    double reduced_radius, effective_mass, per_separation;  // dF/dh = per_separation · dF/dr
  };
  const Case cases[] = {{"pair", s.particle_pair, 0.25 * smallest, 0.5 * mass, 1.0},
                        {"wall", s.wall_pair, (mirror ? 0.25 : 0.5) * smallest, mass, mirror ? 2.0 : 1.0}};
  std::string said;
  for (const Case& c : cases) {
    const double stiffness = c.per_separation * attraction_stiffness(s, c.material, c.reduced_radius, s.design_load);
    if (!(stiffness > 0.0)) continue;
    const double own = s.stability_factor * std::sqrt(c.effective_mass / stiffness);
    said += fmt::format("attraction ({}): k = {:.4g}, limit {:.4g}{}; ", c.name, stiffness, own,
                        own < limit ? " (the tighter)" : "");
    limit = std::min(limit, own);
  }
  return said;
}

// The fastest any wall with a prescribed motion moves: a rotation's at its corner farthest from
// the axis (of the mesh surface it turns, or of the box).
double fastest_wall(const Settings& s) {
  double fastest = 0.0;
  for (const NamedMotion& named : s.wall_motions) {
    const WallMotion& m = named.motion;
    if (m.kind == MotionKind::translation) fastest = std::max(fastest, norm(m.velocity));
    if (m.kind == MotionKind::vibration) fastest = std::max(fastest, m.amplitude * 2.0 * std::numbers::pi * m.frequency);
    if (m.kind != MotionKind::rotation) continue;
    double reach = 0.0;
    auto farther = [&](const Vec3& x) {
      const Vec3 d = x - m.centre;
      reach = std::max(reach, s.dimension == 3 ? norm(cross(m.axis, d)) : std::hypot(d[0], d[1]));
    };
    if (s.container == ContainerKind::mesh) {
      for (const MeshSurface& surface : s.mesh_surfaces)
        if (surface.name == named.wall)
          for (const Vec3& x : surface.mesh.vertices) farther(x);
    } else {
      const double w = 0.5 * s.box.width, across = s.dimension == 3 ? 0.5 * s.box.depth : 0.0;
      for (const double x : {-w, w})
        for (const double y : {-across, across})
          for (const double z : {0.0, s.box.height}) farther(s.dimension == 3 ? Vec3{{x, y, z}} : Vec3{{x, z, 0.0}});
    }
    fastest = std::max(fastest, std::abs(m.angular_velocity) * reach);
  }
  return fastest;
}

}  // namespace

BondNumbers bond_numbers(const Settings& s) {
  const double d = s.sizes.mean_diameter(), mass = s.dimension == 2 ? d * d : d * d * d;
  double g = 0.0;
  for (const double component : s.gravity) g += component * component;
  g = s.gravity.empty() ? 1.0 : std::sqrt(g);
  const double weight = mass * g;
  const bool mirror = s.conventions.wall == WallModel::mirror;
  return {cohesion::largest_attraction(s.cohesion, s.particle_pair, 0.25 * d) / weight,
          cohesion::largest_attraction(s.cohesion, s.wall_pair, (mirror ? 0.25 : 0.5) * d) / weight, d};
}

double impact_speed(const Settings& s) {
  const int d = s.dimension;
  const double random_speed = std::sqrt(static_cast<double>(d)) * s.fill.random_speed;
  // The highest fall before the first impact: the insertion slab, the lattice's top layer,
  // or (particles from a file) the container's height.
  double drop = 0.0;
  switch (s.fill.method) {
    case FillMethod::gradual:
      drop = s.fill.slab == SlabPlacement::surface ? s.fill.gap + s.fill.thickness + 1.0
                                                   : (s.container == ContainerKind::hopper ? s.hopper.height
                                                                                          : s.box.height);
      break;
    case FillMethod::lattice: drop = lattice_top_height(s); break;
    case FillMethod::file:
    case FillMethod::none:
      drop = s.container == ContainerKind::hopper ? s.hopper.height : s.box.height;
      if (s.container == ContainerKind::mesh) {  // from the lowest corner to the highest
        double low = INFINITY, high = -INFINITY;
        for (const MeshSurface& surface : s.mesh_surfaces)
          for (const Vec3& x : surface.mesh.vertices) low = std::min(low, x[2]), high = std::max(high, x[2]);
        drop = high > low ? high - low : 0.0;
      }
      break;
  }
  // A moving wall meets a particle at its speed besides the particle's own.
  return std::sqrt(s.fill.initial_speed * s.fill.initial_speed + 2.0 * drop) + random_speed + fastest_wall(s);
}

double time_step_limit(const Settings& s, std::string* detail) {
  const double smallest = s.sizes.smallest();
  const double mass = s.dimension == 2 ? smallest * smallest : smallest * smallest * smallest;
  const double effective_mass = 0.5 * mass;  // two of the smallest particles
  const double impact_speed = hopperdem::impact_speed(s);
  const PairShape shape{smallest, 0.25 * smallest};
  return std::visit(
      [&](const auto& law) {
        const double cutoff = law.cutoff_ratio() * shape.sigma;
        const double r_impact = separation_where([&](double r) { return law.energy(r, shape); }, cutoff,
                                                 0.5 * effective_mass * impact_speed * impact_speed);
        const double r_load = separation_where([&](double r) { return law.force(r, shape); }, cutoff, s.design_load);
        const double k_max = std::max(law.stiffness(r_impact, shape), law.stiffness(r_load, shape));
        const double normal_limit = s.stability_factor * std::sqrt(effective_mass / k_max);
        double limit = normal_limit;
        const std::string rolling = rolling_spring_limit(s, smallest, mass, k_max, limit);
        const std::string attraction = attraction_limit(s, smallest, mass, limit);
        if (detail)
          *detail = rolling + attraction + fmt::format(
              "stiffest contact: k_N = {:.4g} (impact at {:.3g} \u221a(g\u03c3) reaches k_N = {:.4g}; the design load "
              "time.design_load = {} mg reaches k_N = {:.4g}), m_eff = {:.4g}; limit = time.stability_factor ({}) "
              "\u00d7 \u221a(m_eff/k_N) = {:.4g}",
              k_max, impact_speed, law.stiffness(r_impact, shape), s.design_load, law.stiffness(r_load, shape),
              effective_mass, s.stability_factor, normal_limit);
        return limit;
      },
      s.law);
}

}  // namespace hopperdem
