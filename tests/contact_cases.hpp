#pragma once
// The contacts every law, tangential model, convention, rolling and cohesion model combine to,
// for the tests that run a discharging hopper through each (the vector pass against the scalar
// loop, the mixed-precision pass against the double one).
#include <random>
#include <string>
#include <variant>
#include <vector>

#include "hopperdem/sim/settings.hpp"
#include "scenes.hpp"

namespace hopperdem::contact_cases {

struct Case {
  std::string name;
  NormalLaw law;
  TangentialModel tangential;
  ContactConventions conventions;
  RollingModel rolling = NoRolling{};
  CohesionModel cohesion = NoCohesion{};
};

inline bool limited(const Case& c) { return c.name.find("limited") != std::string::npos; }

// The case's models and the materials they read, and a time step they hold at; how many steps
// a run of 0.4 time units takes.
inline int apply(const Case& c, Settings& s) {
  s.law = c.law;
  s.tangential = c.tangential;
  s.conventions = c.conventions;
  s.rolling = c.rolling;
  s.particle_pair.rolling_friction = 0.2;
  s.wall_pair.rolling_friction = 0.1;
  s.cohesion = c.cohesion;
  s.particle_pair.surface_energy = 0.5;
  s.wall_pair.surface_energy = 0.3;
  s.particle_pair.bridge_volume = 1e-3;
  s.particle_pair.surface_tension = 0.5;
  s.particle_pair.contact_angle = 20.0;
  s.wall_pair.bridge_volume = 2e-3;
  s.wall_pair.surface_tension = 0.3;
  s.step = std::holds_alternative<HertzLaw>(c.law) ? 5e-4 : 1e-3;
  s.removal_depth = 0.1;  // removals early in the run
  s.open = s.step;  // discharging once the particles are in (an empty hopper at t = 0 would be done)
  if (limited(c))  // dashpots beyond m_eff/Δt: the limit acts
    s.particle_pair.normal_damping = s.particle_pair.tangential_damping = s.particle_pair.rolling_damping = 500.0;
  return static_cast<int>(0.4 / s.step);
}

inline std::vector<Case> cases() {
  ContactConventions spec, other;
  other.damping = DampingModel::mass_proportional;
  other.tangential_slope = DampingSlope::current;
  other.coulomb_cap = CoulombCap::elastic;
  other.lever_arm = LeverArm::radius;
  other.no_attraction = false;
  other.wall = WallModel::plane;
  std::vector<Case> all;
  const std::pair<const char*, NormalLaw> laws[] = {
      {"hooke", HookeLaw{500.0}},
      {"hertz", HertzLaw{5000.0}},
      {"ci36", ContinuousLaw{36.0, 1.2}},
      {"ci36.5", ContinuousLaw{36.5, 1.2}}};  // a power std::pow takes, lane by lane
  for (const auto& [law_name, law] : laws)
    for (const auto& [model_name, model] :
         {std::pair<const char*, TangentialModel>{"mindlin", MindlinTangential{}}, {"linear", LinearTangential{}}})
      for (const auto& [convention_name, conventions] : {std::pair{"spec", spec}, std::pair{"other", other}})
        all.push_back({std::string(law_name) + "+" + model_name + "/" + convention_name, law, model, conventions});
  ContactConventions absolute;
  absolute.damping = DampingModel::absolute;  // with dashpots beyond m_eff/Δt (below): the limit acts
  all.push_back({"ci36+mindlin/absolute-limited", ContinuousLaw{36.0, 1.2}, MindlinTangential{}, absolute});
  all.push_back({"hooke+linear/absolute-limited", HookeLaw{500.0}, LinearTangential{}, absolute});
  // the rolling slot's models beside the others
  all.push_back({"hertz+mindlin+constant/spec", HertzLaw{5000.0}, MindlinTangential{}, spec, ConstantRolling{}});
  all.push_back({"hertz+mindlin+epsd/spec", HertzLaw{5000.0}, MindlinTangential{}, spec, EpsdRolling{}});
  all.push_back({"ci36+linear+constant/other", ContinuousLaw{36.0, 1.2}, LinearTangential{}, other, ConstantRolling{}});
  all.push_back({"ci36+linear+epsd/other", ContinuousLaw{36.0, 1.2}, LinearTangential{}, other, EpsdRolling{}});
  all.push_back({"hooke+mindlin+epsd/absolute-limited", HookeLaw{500.0}, MindlinTangential{}, absolute, EpsdRolling{}});
  // the cohesion slot's models beside the others
  all.push_back({"hertz+mindlin+jkr/spec", HertzLaw{5000.0}, MindlinTangential{}, spec, NoRolling{}, JkrCohesion{}});
  all.push_back({"hertz+linear+epsd+jkr/other", HertzLaw{5000.0}, LinearTangential{}, other, EpsdRolling{}, JkrCohesion{}});
  all.push_back({"ci36+mindlin+bridge/spec", ContinuousLaw{36.0, 1.2}, MindlinTangential{}, spec, NoRolling{},
                 LiquidBridge{}});
  all.push_back({"hooke+linear+constant+bridge/absolute-limited", HookeLaw{500.0}, LinearTangential{}, absolute,
                 ConstantRolling{}, LiquidBridge{}});
  return all;
}

// The scene's particles thrown about and downwards, into each simulation given: contacts slide
// and particles leave within the steps.
template <int D, class... Simulations>
void throw_in(const scenes::PackedHopper<D>& scene, Simulations&... simulations) {
  std::mt19937_64 random(11);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (const auto& [x, diameter] : scene.particles) {
    Vec<D> v;
    for (int k = 0; k < D; ++k) v[k] = unit(random);
    v[D - 1] -= 2.5;
    (simulations.add_particle(x, v, Spin<D>{}, diameter), ...);
  }
}

}  // namespace hopperdem::contact_cases
