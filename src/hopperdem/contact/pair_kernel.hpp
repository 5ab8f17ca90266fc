#pragma once
// The particle–particle force pass over a range of the pair list, vectorised across contacts
// with Google Highway and dispatched at run time to the widest instruction set the CPU has
// (AVX-512, AVX2 on x86-64; NEON or SVE on aarch64; else the scalar baseline). Its contacts are contact_force's
// (the scalar reference) code, contact_model-inl.hpp, on lanes, so its forces, torques and
// histories are the same to the last bit, on every target; forces are added in list order. A vector of consecutive entries at a time: all lanes computed, those
// not in contact masked (their histories deleted), the others' results added in order.
#include <cstddef>
#include <cstdint>
#include <vector>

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

// Where a pass adds a contact's force and torque on one of its particles. On one thread: into
// the particle arrays. On several, each over a contiguous share of the list: a share adds
// straight into the particles it is the first share to touch, and defers its terms on the
// others, which are added after the pass in share order (engine.cpp). Every particle's terms are
// then summed in list order, as on one thread: the same bits on any thread count.
template <int D>
struct ForceSink {
  struct Deferred {
    std::uint32_t slot;
    Vec<D> force;
    Spin<D> torque;
  };
  Vec<D>* force;
  Spin<D>* torque;
  // per slot, the first share of the list that touches it (null: one share, all added here)
  const std::uint16_t* first_share = nullptr;
  std::uint16_t share = 0;
  std::vector<Deferred>* deferred = nullptr;

  // Adds `f` and `t` on the particle in `slot` (a - b rounds as a + (-b): the second particle of
  // a pair gets -f, as the loop's force[j] -= f gave it). kOneShare: the caller knows that
  // first_share is null (a hot loop tests that once, not per term).
  template <bool kOneShare = false>
  void add(std::uint32_t slot, const Vec<D>& f, const Spin<D>& t) {
    if constexpr (!kOneShare)
      if (first_share && first_share[slot] != share) {
        deferred->push_back({slot, f, t});
        return;
      }
    force[slot] += f;
    torque[slot] += t;
  }
};

template <int D>
struct PairPass {
  // the particles
  const ParticleRows* rows;
  // the list and its histories, entries [begin, end)
  const PairIndices* pairs;
  Vec<D>* history;
  Spin<D>* rolling_history;  // beside `history` where the rolling model keeps one (else unused)
  double* bond;              // beside `history` where the cohesion model keeps one (else unused)
  std::size_t begin, end;
  // the first ghost's slot (over MPI ranks; no ghosts: the particle count or more)
  std::size_t first_ghost;
  // the contact
  NormalLaw law;
  TangentialModel tangential;
  RollingModel rolling;
  CohesionModel cohesion;
  MaterialPair material;
  ContactConventions conventions;
  double cutoff_ratio, dt;
  // accumulated into
  ForceSink<D> sink;
  ContactCounters* counters;
};

// A batch of contacts whose geometry the caller has found (the particle–wall contacts): a
// ContactGeometry and a δ_t per contact, field by field, for contact_force in lanes.
template <int D>
struct ContactBatch {
  static constexpr std::size_t kCapacity = 64;  // a multiple of every target's lane count
  static constexpr int kSpins = D == 3 ? 3 : 1;  // an angular quantity's components
  alignas(64) double normal[D][kCapacity], relative_velocity[D][kCapacity], displacement[D][kCapacity];
  alignas(64) double separation[kCapacity], inverse_separation[kCapacity], sigma[kCapacity],
      reduced_radius[kCapacity], cutoff[kCapacity], mass[kCapacity];
  // the rolling slot's (filled where the rolling model is not "none")
  alignas(64) double spin[kSpins][kCapacity], rolling_history[kSpins][kCapacity];
  alignas(64) double rolling_radius[kCapacity], rolling_inertia[kCapacity];
  // the cohesion model's bond (1: bonded), updated in place (read where it is not "none")
  alignas(64) double bond[kCapacity];
  // the results (ContactResult); `displacement` and `rolling_history` are updated in place
  alignas(64) double force_on_i[D][kCapacity], tangential[D][kCapacity], rolling_torque[kSpins][kCapacity];
  alignas(64) double elastic_normal[kCapacity], total_normal[kCapacity], normal_stiffness[kCapacity];
  std::size_t count = 0;
  bool rolling = false;  // the rolling slot's fields are filled and read

  void add(const ContactGeometry<D>& g, const Vec<D>& history, const Spin<D>& rolling_spring, double bonded = 0.0) {
    bond[count] = bonded;
    put(count++, g, history, rolling_spring);
  }
  // Entries [count, end) made copies of the last (lanes computed but not used).
  void pad_to(std::size_t end) {
    for (std::size_t m = count; m < end; ++m) {
      put(m, geometry(count - 1), get(displacement, count - 1),
          rolling ? get_spin(rolling_history, count - 1) : Spin<D>{});
      bond[m] = bond[count - 1];
    }
  }
  Vec<D> get(const double (&field)[D][kCapacity], std::size_t m) const {
    Vec<D> v;
    for (int k = 0; k < D; ++k) v[k] = field[k][m];
    return v;
  }
  Spin<D> get_spin(const double (&field)[kSpins][kCapacity], std::size_t m) const {
    if constexpr (D == 3) return {{field[0][m], field[1][m], field[2][m]}};
    else return field[0][m];
  }
  ContactGeometry<D> geometry(std::size_t m) const {
    ContactGeometry<D> g{get(normal, m), separation[m], inverse_separation[m], {sigma[m], reduced_radius[m]},
                         cutoff[m],      mass[m],       get(relative_velocity, m)};
    if (rolling) {
      g.relative_spin = get_spin(spin, m);
      g.rolling_radius = rolling_radius[m];
      g.rolling_inertia = rolling_inertia[m];
    }
    return g;
  }
  // What contact_force gave for contact m, where the vector kernel does not take it.
  void set_result(std::size_t m, const ContactResult<D>& f, const Vec<D>& history, const Spin<D>& rolling_spring,
                  double bonded) {
    bond[m] = bonded;
    for (int k = 0; k < D; ++k) {
      force_on_i[k][m] = f.force_on_i[k];
      tangential[k][m] = f.tangential[k];
      displacement[k][m] = history[k];
    }
    elastic_normal[m] = f.elastic_normal;
    total_normal[m] = f.total_normal;
    normal_stiffness[m] = f.normal_stiffness;
    if (rolling) {
      set_spin(rolling_torque, m, f.rolling_torque);
      set_spin(rolling_history, m, rolling_spring);
    }
  }

 private:
  void set_spin(double (&field)[kSpins][kCapacity], std::size_t m, const Spin<D>& w) {
    if constexpr (D == 3)
      for (int k = 0; k < 3; ++k) field[k][m] = w[k];
    else
      field[0][m] = w;
  }
  void put(std::size_t m, const ContactGeometry<D>& g, const Vec<D>& history, const Spin<D>& rolling_spring) {
    for (int k = 0; k < D; ++k) {
      normal[k][m] = g.normal[k];
      relative_velocity[k][m] = g.relative_velocity[k];
      displacement[k][m] = history[k];
    }
    separation[m] = g.separation;
    inverse_separation[m] = g.inverse_separation;
    sigma[m] = g.shape.sigma;
    reduced_radius[m] = g.shape.reduced_radius;
    cutoff[m] = g.cutoff;
    mass[m] = g.effective_mass;
    if (rolling) {
      set_spin(spin, m, g.relative_spin);
      set_spin(rolling_history, m, rolling_spring);
      rolling_radius[m] = g.rolling_radius;
      rolling_inertia[m] = g.rolling_inertia;
    }
  }
};

void vector_pair_pass(const PairPass<2>& pass);
void vector_pair_pass(const PairPass<3>& pass);
// The same pass in mixed precision (pair_kernel_mixed.cpp): the contact in float lanes, from a
// separation found in double; histories stored in double, forces added to the double sums in
// list order (the same bits on any thread count, not the double pass's bits).
void mixed_pair_pass(const PairPass<2>& pass);
void mixed_pair_pass(const PairPass<3>& pass);
// contact_force on every contact of the batch (the same bits), counted into `counters`.
void vector_contact_batch(ContactBatch<2>& batch, const NormalLaw& law, const TangentialModel& tangential,
                          const RollingModel& rolling, const CohesionModel& cohesion, const MaterialPair& material,
                          const ContactConventions& conventions, double dt, ContactCounters& counters);
void vector_contact_batch(ContactBatch<3>& batch, const NormalLaw& law, const TangentialModel& tangential,
                          const RollingModel& rolling, const CohesionModel& cohesion, const MaterialPair& material,
                          const ContactConventions& conventions, double dt, ContactCounters& counters);
// The same one contact at a time through contact_force (contact_batch.cpp), the reference.
template <int D>
void scalar_contact_batch(ContactBatch<D>& batch, const NormalLaw& law, const TangentialModel& tangential,
                          const RollingModel& rolling, const CohesionModel& cohesion, const MaterialPair& material,
                          const ContactConventions& conventions, double dt, ContactCounters& counters);

// The instruction set the dispatch chose ("AVX3", "AVX2", ...).
const char* vector_target();

}  // namespace hopperdem
