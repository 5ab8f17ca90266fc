#pragma once
// Particle data as one array per field (structure of arrays): the force loop streams
// positions and velocities without dragging cold fields through the cache, and a later MPI
// decomposition can pack and ship particles field by field. Every particle carries a
// permanent global id; nothing else may identify it across steps (array slots change on
// removal and, later, on sorting and migration).
#include <cstdint>
#include <vector>

#include "hopperdem/math/vec.hpp"

namespace hopperdem {

using ParticleId = std::uint64_t;

template <int D>
struct Particles {
  // hot: read or written every step
  std::vector<Vec<D>> position;
  std::vector<Vec<D>> velocity;
  std::vector<Vec<D>> force;
  std::vector<Spin<D>> angular_velocity;
  std::vector<Spin<D>> torque;
  std::vector<double> inverse_mass;
  std::vector<double> inverse_inertia;
  std::vector<double> diameter;
  // cold
  std::vector<double> mass;
  std::vector<ParticleId> id;
  std::vector<char> discharged;  // has crossed the outlet plane downwards after t_open

  std::size_t size() const { return id.size(); }
  bool empty() const { return id.empty(); }

  void add(ParticleId pid, const Vec<D>& x, const Vec<D>& v, const Spin<D>& w, double d) {
    const double m = particle_mass<D>(d);
    position.push_back(x);
    velocity.push_back(v);
    force.push_back({});
    angular_velocity.push_back(w);
    torque.push_back({});
    inverse_mass.push_back(1.0 / m);
    inverse_inertia.push_back(1.0 / moment_of_inertia<D>(m, d));
    diameter.push_back(d);
    mass.push_back(m);
    id.push_back(pid);
    discharged.push_back(0);
  }

  // Removes every particle whose flag is set, keeping the order of the rest (so results do
  // not depend on which particles happened to leave).
  void remove_flagged(const std::vector<char>& remove) {
    std::size_t kept = 0;
    for (std::size_t i = 0; i < size(); ++i) {
      if (remove[i]) continue;
      if (kept != i) {
        position[kept] = position[i];
        velocity[kept] = velocity[i];
        force[kept] = force[i];
        angular_velocity[kept] = angular_velocity[i];
        torque[kept] = torque[i];
        inverse_mass[kept] = inverse_mass[i];
        inverse_inertia[kept] = inverse_inertia[i];
        diameter[kept] = diameter[i];
        mass[kept] = mass[i];
        id[kept] = id[i];
        discharged[kept] = discharged[i];
      }
      ++kept;
    }
    resize(kept);
  }

private:
  void resize(std::size_t n) {
    position.resize(n);
    velocity.resize(n);
    force.resize(n);
    angular_velocity.resize(n);
    torque.resize(n);
    inverse_mass.resize(n);
    inverse_inertia.resize(n);
    diameter.resize(n);
    mass.resize(n);
    id.resize(n);
    discharged.resize(n);
  }
};

}  // namespace hopperdem
