#pragma once
// What the run's filling means for the time step: the highest fall before a particle's first
// impact, and the largest stable Δt (the scenario's check; the engine's health message).
#include <string>

#include "hopperdem/sim/settings.hpp"

namespace hopperdem {

// Height of the top layer of the en-masse lattice (fill.method = "lattice"), roughly.
double lattice_top_height(const Settings& s);

// The fastest impact the time step is made for: a fall from the filling's highest start
// (fill.initial_speed at its top), the fill's random speed and the fastest moving wall's.
double impact_speed(const Settings& settings);

// Largest stable Δt for these settings (SPEC §5 and PHYSICS §4): stability_factor ·
// √(m_eff/k_max), with k_max the stiffness at the larger of the design load and the
// overlap an impact at the fastest expected speed reaches. `detail` receives how.
double time_step_limit(const Settings& settings, std::string* detail = nullptr);

// The cohesion model's Bond numbers, Bo = F_max/(m g): its largest attraction (JKR's pull-off
// force, a bridge's force at touch) over the weight of a particle of the mean diameter, for a
// pair of them and for one on a wall (R* as contact.wall_model has it). 0 without cohesion.
struct BondNumbers {
  double pair = 0, wall = 0;
  double diameter = 1;  // the mean diameter they are for
};
BondNumbers bond_numbers(const Settings& settings);

}  // namespace hopperdem
