#pragma once
// The particle–particle force pass over a range of the pair list, vectorised across contacts
// with Google Highway and dispatched at run time to the widest instruction set the CPU has
// (AVX-512, AVX2, SSE4 on x86-64; NEON or SVE on aarch64). It does the arithmetic of
// contact_force (the scalar reference) in the same order with the same roundings, so its
// forces, torques and histories are the same to the last bit, on every target; forces are
// added in list order. In three steps per block of the list: the pairs in contact are listed
// (the others' histories deleted), their contacts computed a vector of lanes at a time, and
// the results added to the particles in order.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "hopperdem/contact/contact_force.hpp"
#include "hopperdem/contact/normal_laws.hpp"

namespace hopperdem {

// One entry of the pair list: particle slots.
struct PairIndices {
  std::uint32_t i, j;
};

// What the contact needs of a pair's two particles that stays fixed while the pair does, per
// list entry (structure of arrays): loaded in order by the vector pass instead of gathered
// from the particles, and two divisions fewer per contact. The same expressions as
// pair_contact's, so the same bits.
struct PairConstants {
  std::vector<double> diameter_i, diameter_j;
  std::vector<double> inverse_diameter_sum;  // 1/(d_i + d_j)
  std::vector<double> effective_mass;        // 1/(1/m_i + 1/m_j)

  template <class Particles>
  void set(std::size_t k, const Particles& p, std::uint32_t i, std::uint32_t j) {
    diameter_i[k] = p.diameter[i];
    diameter_j[k] = p.diameter[j];
    inverse_diameter_sum[k] = 1.0 / (p.diameter[i] + p.diameter[j]);
    effective_mass[k] = 1.0 / (p.inverse_mass[i] + p.inverse_mass[j]);
  }
  void move(std::size_t from, std::size_t to) {
    for (auto* field : {&diameter_i, &diameter_j, &inverse_diameter_sum, &effective_mass}) (*field)[to] = (*field)[from];
  }
  void resize(std::size_t n) {
    for (auto* field : {&diameter_i, &diameter_j, &inverse_diameter_sum, &effective_mass}) field->resize(n);
  }
};

template <int D>
struct PairPass {
  // the particles
  const Vec<D>* position;
  const Vec<D>* velocity;
  const Spin<D>* angular_velocity;
  // the list, its constants and histories, entries [begin, end)
  const PairIndices* pairs;
  const PairConstants* constants;
  Vec<D>* history;
  std::size_t begin, end;
  // the contact
  NormalLaw law;
  TangentialModel tangential;
  MaterialPair material;
  ContactConventions conventions;
  double cutoff_ratio, dt;
  // accumulated into
  Vec<D>* force;
  Spin<D>* torque;
  ContactCounters* counters;
};

// Whether the vector pass covers this law: all but a CI exponent n whose n + 1 is not an
// integer up to 1024 (std::pow has no vector twin that rounds alike); the caller then loops
// over contact_force itself.
bool vector_pass_covers(const NormalLaw& law);
void vector_pair_pass(const PairPass<2>& pass);
void vector_pair_pass(const PairPass<3>& pass);
// The instruction set the dispatch chose ("AVX3", "AVX2", ...).
const char* vector_target();

}  // namespace hopperdem
