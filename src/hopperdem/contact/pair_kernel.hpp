#pragma once
// The particle–particle force pass over a range of the pair list, vectorised across contacts
// with Google Highway and dispatched at run time to the widest instruction set the CPU has
// (AVX-512, AVX2, SSE4 on x86-64; NEON or SVE on aarch64). It does the arithmetic of
// contact_force (the scalar reference) in the same order with the same roundings, so its
// forces, torques and histories are the same to the last bit, on every target; forces are
// added in list order. A vector of consecutive entries at a time: all lanes computed, those
// not in contact masked (their histories deleted), the others' results added in order.
#include <cstddef>
#include <cstdint>

#include "hopperdem/contact/contact_force.hpp"
#include "hopperdem/contact/normal_laws.hpp"
#include "hopperdem/particles/particles.hpp"

namespace hopperdem {

// One entry of the pair list: particle slots.
struct PairIndices {
  std::uint32_t i, j;
};

// What the pass reads of one particle, in three rows of four doubles: position and diameter,
// velocity and inverse mass, angular velocity (padded with zeros). A lane loads a particle's
// row whole where the CPU can (AVX-512) and the rows of a vector's lanes are transposed into
// lanes: cheaper than gathering each quantity from its own array.
struct alignas(32) ParticleRows {
  static constexpr int kPosition = 0, kVelocity = 4, kSpin = 8;
  double c[12];
};
template <int D>
void pack_rows(const Particles<D>& particles, std::size_t begin, std::size_t end, ParticleRows* rows);

template <int D>
struct PairPass {
  // the particles
  const ParticleRows* rows;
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
