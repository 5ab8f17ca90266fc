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

#include "hopperdem/contact/contact_force.hpp"
#include "hopperdem/contact/normal_laws.hpp"

namespace hopperdem {

// One entry of the pair list: particle slots.
struct PairIndices {
  std::uint32_t i, j;
};

template <int D>
struct PairPass {
  // the particles
  const Vec<D>* position;
  const Vec<D>* velocity;
  const Spin<D>* angular_velocity;
  const double* diameter;
  const double* inverse_mass;
  // the list and its histories, entries [begin, end)
  const PairIndices* pairs;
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
