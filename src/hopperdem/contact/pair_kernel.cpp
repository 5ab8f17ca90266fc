// The vector pair pass and wall batches (pair_kernel.hpp). Compiled once per instruction set
// by Highway's foreach_target. The contact itself is contact_model-inl.hpp's, the same code as
// the scalar reference's, here on a vector of contacts; this file gathers the contacts into
// lanes and adds their forces in list order. The tests VectorPairPass.* check the whole pass
// (gathers, masks, partial vectors, histories) against the scalar loop on every law and model.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "hopperdem/contact/pair_kernel.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include <algorithm>
#include <bit>
#include <cmath>

#include "hopperdem/contact/pair_kernel.hpp"

HWY_BEFORE_NAMESPACE();
namespace hopperdem::HWY_NAMESPACE {
namespace {

#include "hopperdem/contact/pair_lanes-inl.hpp"

template <int D>
struct PartialStores {  // the last, partial vector's histories and bonds, through lanes
  static constexpr int kSpin = D == 3 ? 3 : 1;
  alignas(64) double history[D][HWY_MAX_BYTES / 8], rolling_history[kSpin][HWY_MAX_BYTES / 8], bond[HWY_MAX_BYTES / 8];
};

template <int D, class Law, class Tangential, class Rolling, class Cohesion>
void pass(const PairPass<D>& p, const Law& law, const Tangential& tangential, const Rolling& rolling,
          const Cohesion& cohesion) {
  const DF d;
  const DI di;
  const hn::RebindToUnsigned<DI> du;
  const std::size_t lanes = hn::Lanes(d);
  const MaterialPair& material = p.material;
  const ContactConventions& conventions = p.conventions;
  const Dashpot dashpot{conventions.damping, conventions.limit_damping, p.dt};
  const bool by_ratio = conventions.lever_arm == LeverArm::diameter_ratio;
  LaneCounters counters{0, 0, hn::Zero(d), hn::Zero(d), hn::Zero(d)};
  std::uint64_t contacts = 0;
  PartialStores<D> out;
  LaneResults<D, double> results;
  ForceSink<D> sink = p.sink;

  // A vector of entries at a time, in list order. Most entries of the contact list touch, so
  // every lane is computed and those that do not touch are masked: no listing of the touching
  // ones first. The entries' indices are read as one 64-bit word each (i low, j high).
  static_assert(sizeof(PairIndices) == sizeof(std::uint64_t) && std::endian::native == std::endian::little);
  const auto* words = reinterpret_cast<const std::uint64_t*>(p.pairs);
  const auto first_ghost = static_cast<std::int64_t>(std::min<std::size_t>(p.first_ghost, INT64_MAX));
  for (std::size_t first = p.begin; first < p.end; first += lanes) {
    const std::size_t count = std::min(lanes, p.end - first);
    const M in_range = hn::FirstN(d, count);
    // Lanes past the end repeat the last entry (their results unused).
    const VI entry = hn::Min(hn::Add(hn::Iota(di, 0), hn::Set(di, static_cast<std::int64_t>(first))),
                             hn::Set(di, static_cast<std::int64_t>(first + count - 1)));
    const auto word = count == lanes ? hn::LoadU(du, words + first) : hn::GatherIndex(du, words, entry);
    const VI i = hn::BitCast(di, hn::And(word, hn::Set(du, 0xffffffffu))), j = hn::BitCast(di, hn::ShiftRight<32>(word));
    const RowLanes place_i = row_lanes(p.rows, i, ParticleRows::kPosition);
    const RowLanes place_j = row_lanes(p.rows, j, ParticleRows::kPosition);
    const VVec<D> separation_vector = minus(first_of<D>(place_j), first_of<D>(place_i));
    const V r2 = dot(separation_vector, separation_vector);
    const V diameter_i = place_i.c[D], diameter_j = place_j.c[D];
    const V diameter_sum = hn::Add(diameter_i, diameter_j);
    const V sigma = hn::Mul(hn::Set(d, 0.5), diameter_sum);
    const V cutoff = hn::Mul(hn::Set(d, p.cutoff_ratio), sigma);
    M valid = hn::And(in_range, hn::Lt(r2, hn::Mul(cutoff, cutoff)));  // in contact
    // A cohesion model's bonds: a bonded entry may hold beyond the cut-off (the model decides).
    V bond = hn::Zero(d);
    if constexpr (Cohesion::kBond) {
      bond = count == lanes ? hn::LoadU(d, p.bond + first) : hn::GatherIndex(d, p.bond, entry);
      valid = hn::Or(valid, hn::And(in_range, hn::Gt(bond, hn::Zero(d))));
    }
    if (hn::AllFalse(d, valid)) {  // none touches: their histories are deleted (SPEC §3.3)
      std::fill(p.history + first, p.history + first + count, Vec<D>{});
      if constexpr (Rolling::kHistory) std::fill(p.rolling_history + first, p.rolling_history + first + count, Spin<D>{});
      if constexpr (Cohesion::kBond) std::fill(p.bond + first, p.bond + first + count, 0.0);
      continue;
    }

    // The contacts (pair_contact, contact_force).
    const V r = hn::Sqrt(r2);
    const V inverse_r = hn::Div(hn::Set(d, 1.0), r);
    const VVec<D> normal = scaled(separation_vector, inverse_r);
    // 1/(d_i + d_j) and m_eff are found here rather than kept per pair: streaming them in
    // from memory cost more than the two divisions once the list outgrew the cache.
    const V inverse_sum = hn::Div(hn::Set(d, 1.0), diameter_sum);
    const V lever_i = by_ratio ? hn::Mul(hn::Mul(r, diameter_i), inverse_sum) : hn::Mul(hn::Set(d, 0.5), diameter_i);
    const V lever_j = by_ratio ? hn::Sub(r, lever_i) : hn::Mul(hn::Set(d, 0.5), diameter_j);
    const VVec<D> arm_i = scaled(normal, lever_i), arm_j = scaled(normal, lever_j);
    const RowLanes motion_i = row_lanes(p.rows, i, ParticleRows::kVelocity);
    const RowLanes motion_j = row_lanes(p.rows, j, ParticleRows::kVelocity);
    const VSpin<D> spin_i = spin_of<D>(row_lanes(p.rows, i, ParticleRows::kSpin));
    const VSpin<D> spin_j = spin_of<D>(row_lanes(p.rows, j, ParticleRows::kSpin));
    const VVec<D> velocity_i = plus(first_of<D>(motion_i), spin_cross(spin_i, arm_i));
    const VVec<D> velocity_j = minus(first_of<D>(motion_j), spin_cross(spin_j, arm_j));
    const V reduced_radius = hn::Mul(hn::Mul(hn::Mul(hn::Set(d, 0.5), diameter_i), diameter_j), inverse_sum);
    const V mass = hn::Div(hn::Set(d, 1.0), hn::Add(motion_i.c[D], motion_j.c[D]));
    const VVec<D> relative_velocity = minus(velocity_i, velocity_j);

    // A pair with a ghost (the other rank's particle) is counted where its lower id is owned.
    const M owned_i = hn::RebindMask(d, hn::Lt(i, hn::Set(di, first_ghost)));
    const M counted = hn::And(valid, owned_i);
    GeometryLanes<D> geometry{normal, relative_velocity, r, inverse_r, sigma, reduced_radius, cutoff, mass, {}, {}, {},
                              counted};
    VSpin<D> rolling_spring{};
    if constexpr (Rolling::kTorque) {
      geometry.spin = minus(spin_i, spin_j);
      geometry.rolling_radius = reduced_radius;
      // q = (1/(m_i d_i²) + 1/(m_j d_j²))⁻¹ = d_i² d_j² / (d_j²/m_i + d_i²/m_j)
      const V di2 = hn::Mul(diameter_i, diameter_i), dj2 = hn::Mul(diameter_j, diameter_j);
      geometry.rolling_inertia =
          hn::Div(hn::Mul(di2, dj2), hn::Add(hn::Mul(dj2, motion_i.c[D]), hn::Mul(di2, motion_j.c[D])));
      if constexpr (Rolling::kHistory) rolling_spring = load_spins<D>(p.rolling_history, first, count == lanes, entry);
    }
    VVec<D> displacement;
    if (count == lanes) load_consecutive<D>(p.history + first, displacement);
    else displacement = gather_vec<D>(p.history, times_d<D>(entry));
    const ForceLanes<D> contact = contact_lanes(law, tangential, rolling, cohesion, geometry, displacement,
                                                rolling_spring, bond, material, conventions, dashpot, counters);
    const VVec<D>&force_on_i = contact.force_on_i, &tangential_force_i = contact.tangential;
    if constexpr (Cohesion::kBond) {  // those whose bond broke have ended (their bond is 0)
      valid = hn::And(valid, hn::Gt(bond, hn::Zero(d)));
      if (count == lanes) {
        hn::StoreU(bond, d, p.bond + first);
      } else {
        hn::Store(bond, d, out.bond);
        std::copy(out.bond, out.bond + count, p.bond + first);
      }
    }
    contacts += hn::CountTrue(d, hn::And(valid, owned_i));
    displacement = zero_unless(valid, displacement);  // those not touching: deleted
    if (count == lanes) {
      store_consecutive<D>(displacement, p.history + first);
    } else {  // the last, partial vector: through the lanes' buffer
      for (int k = 0; k < D; ++k) hn::Store(displacement.c[k], d, out.history[k]);
      for (std::size_t m = 0; m < count; ++m)
        for (int k = 0; k < D; ++k) p.history[first + m][k] = out.history[k][m];
    }
    if constexpr (Rolling::kHistory) {
      if constexpr (D == 3) rolling_spring = zero_unless(valid, rolling_spring);
      else rolling_spring = hn::IfThenElseZero(valid, rolling_spring);
      store_spins<D>(rolling_spring, p.rolling_history, first, count, out.rolling_history);
    }
    store_results<D, Rolling::kTorque>(d, force_on_i, arm_i, arm_j, tangential_force_i, contact.rolling_torque, results);
    // The touching ones' forces added in list order.
    std::uint8_t bits[HWY_MAX_BYTES / 64 + 1] = {};
    hn::StoreMaskBits(d, valid, bits);
    add_in_list_order(sink, p.pairs + first, bits, lanes, results);
  }

  fold_counters(d, counters, contacts, *p.counters);
}

template <int D, class Law, class Tangential, class Rolling, class Cohesion>
void batch_pass(ContactBatch<D>& b, const Law& law, const Tangential& tangential, const Rolling& rolling,
                const Cohesion& cohesion, const MaterialPair& material, const ContactConventions& conventions, double dt,
                ContactCounters& into) {
  constexpr int kSpins = ContactBatch<D>::kSpins;
  auto load_spin = [&](const double (&field)[kSpins][ContactBatch<D>::kCapacity], std::size_t m) {
    VSpin<D> w;
    if constexpr (D == 3)
      for (int k = 0; k < 3; ++k) w.c[k] = hn::Load(DF(), field[k] + m);
    else
      w = hn::Load(DF(), field[0] + m);
    return w;
  };
  auto store_spin = [&](const VSpin<D>& w, double (&field)[kSpins][ContactBatch<D>::kCapacity], std::size_t m) {
    if constexpr (D == 3)
      for (int k = 0; k < 3; ++k) hn::Store(w.c[k], DF(), field[k] + m);
    else
      hn::Store(w, DF(), field[0] + m);
  };
  static_assert(ContactBatch<D>::kCapacity % (HWY_MAX_BYTES / sizeof(double)) == 0);
  const DF d;
  const std::size_t lanes = hn::Lanes(d);
  const Dashpot dashpot{conventions.damping, conventions.limit_damping, dt};
  LaneCounters counters{0, 0, hn::Zero(d), hn::Zero(d), hn::Zero(d)};
  std::uint64_t contacts = b.count;
  b.pad_to((b.count + lanes - 1) / lanes * lanes);
  for (std::size_t m = 0; m < b.count; m += lanes) {
    GeometryLanes<D> g;
    VVec<D> displacement;
    for (int k = 0; k < D; ++k) {
      g.normal.c[k] = hn::Load(d, b.normal[k] + m);
      g.relative_velocity.c[k] = hn::Load(d, b.relative_velocity[k] + m);
      displacement.c[k] = hn::Load(d, b.displacement[k] + m);
    }
    g.separation = hn::Load(d, b.separation + m);
    g.inverse_separation = hn::Load(d, b.inverse_separation + m);
    g.sigma = hn::Load(d, b.sigma + m);
    g.reduced_radius = hn::Load(d, b.reduced_radius + m);
    g.cutoff = hn::Load(d, b.cutoff + m);
    g.mass = hn::Load(d, b.mass + m);
    g.counted = hn::FirstN(d, b.count - m);
    VSpin<D> rolling_spring{};
    if constexpr (Rolling::kTorque) {
      g.spin = load_spin(b.spin, m);
      g.rolling_radius = hn::Load(d, b.rolling_radius + m);
      g.rolling_inertia = hn::Load(d, b.rolling_inertia + m);
      rolling_spring = load_spin(b.rolling_history, m);
    }
    V bond = Cohesion::kBond ? hn::Load(d, b.bond + m) : hn::Zero(d);
    const ForceLanes<D> f = contact_lanes(law, tangential, rolling, cohesion, g, displacement, rolling_spring, bond,
                                          material, conventions, dashpot, counters);
    if constexpr (Cohesion::kBond) {  // the broken bonds are no contacts
      hn::Store(bond, d, b.bond + m);
      contacts -= hn::CountTrue(d, hn::AndNot(hn::Gt(bond, hn::Zero(d)), g.counted));
    }
    if constexpr (Rolling::kTorque) {
      store_spin(f.rolling_torque, b.rolling_torque, m);
      store_spin(rolling_spring, b.rolling_history, m);
    }
    for (int k = 0; k < D; ++k) {
      hn::Store(displacement.c[k], d, b.displacement[k] + m);
      hn::Store(f.force_on_i.c[k], d, b.force_on_i[k] + m);
      hn::Store(f.tangential.c[k], d, b.tangential[k] + m);
    }
    hn::Store(f.elastic_normal, d, b.elastic_normal + m);
    hn::Store(f.total_normal, d, b.total_normal + m);
    hn::Store(f.normal_stiffness, d, b.normal_stiffness + m);
  }
  fold_counters(d, counters, contacts, into);
}

template <int D>
void dispatch(const PairPass<D>& p) {
  with_models(p, [&](const auto&... models) { pass<D>(p, models...); });
}

}  // namespace

void PairPass2(const PairPass<2>& p) { dispatch<2>(p); }
void PairPass3(const PairPass<3>& p) { dispatch<3>(p); }
template <int D>
void BatchPass(ContactBatch<D>& b, const NormalLaw& law, const TangentialModel& tangential, const RollingModel& rolling,
               const CohesionModel& cohesion, const MaterialPair& material, const ContactConventions& conventions,
               double dt, ContactCounters& c) {
  std::visit(
      [&]<class Law, class Tangential, class Rolling, class Cohesion>(const Law& l, const Tangential& t, const Rolling& r,
                                                                      const Cohesion& k) {
        if constexpr (kCombines<Cohesion, Law>) batch_pass<D>(b, l, t, r, k, material, conventions, dt, c);
      },
      law, tangential, rolling, cohesion);
}
void BatchPass2(ContactBatch<2>& b, const NormalLaw& law, const TangentialModel& tangential, const RollingModel& rolling,
                const CohesionModel& cohesion, const MaterialPair& material, const ContactConventions& conventions,
                double dt, ContactCounters& c) {
  BatchPass<2>(b, law, tangential, rolling, cohesion, material, conventions, dt, c);
}
void BatchPass3(ContactBatch<3>& b, const NormalLaw& law, const TangentialModel& tangential, const RollingModel& rolling,
                const CohesionModel& cohesion, const MaterialPair& material, const ContactConventions& conventions,
                double dt, ContactCounters& c) {
  BatchPass<3>(b, law, tangential, rolling, cohesion, material, conventions, dt, c);
}
const char* TargetName() { return hwy::TargetName(HWY_TARGET); }

}  // namespace hopperdem::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace hopperdem {

HWY_EXPORT(PairPass2);
HWY_EXPORT(PairPass3);
HWY_EXPORT(TargetName);
HWY_EXPORT(BatchPass2);
HWY_EXPORT(BatchPass3);

template <int D>
void pack_rows(const Particles<D>& particles, std::size_t begin, std::size_t end, ParticleRows* rows) {
  // Element by element: a row built apart and copied whole went through the stack.
  for (std::size_t i = begin; i < end; ++i) {
    double* row = rows[i].c;
    for (int k = 0; k < D; ++k) {
      row[ParticleRows::kPosition + k] = particles.position[i][k];
      row[ParticleRows::kVelocity + k] = particles.velocity[i][k];
    }
    row[ParticleRows::kPosition + D] = particles.diameter[i];
    row[ParticleRows::kVelocity + D] = particles.inverse_mass[i];
    constexpr int kSpins = D == 3 ? 3 : 1;
    if constexpr (D == 3)
      for (int k = 0; k < 3; ++k) row[ParticleRows::kSpin + k] = particles.angular_velocity[i][k];
    else
      row[ParticleRows::kSpin] = particles.angular_velocity[i];
    for (int k = D + 1; k < 4; ++k) row[ParticleRows::kPosition + k] = row[ParticleRows::kVelocity + k] = 0.0;
    for (int k = kSpins; k < 4; ++k) row[ParticleRows::kSpin + k] = 0.0;
  }
}
template void pack_rows(const Particles<2>&, std::size_t, std::size_t, ParticleRows*);
template void pack_rows(const Particles<3>&, std::size_t, std::size_t, ParticleRows*);

void vector_pair_pass(const PairPass<2>& pass) { HWY_DYNAMIC_DISPATCH(PairPass2)(pass); }
void vector_pair_pass(const PairPass<3>& pass) { HWY_DYNAMIC_DISPATCH(PairPass3)(pass); }
void vector_contact_batch(ContactBatch<2>& batch, const NormalLaw& law, const TangentialModel& tangential,
                          const RollingModel& rolling, const CohesionModel& cohesion, const MaterialPair& material,
                          const ContactConventions& conventions, double dt, ContactCounters& counters) {
  HWY_DYNAMIC_DISPATCH(BatchPass2)(batch, law, tangential, rolling, cohesion, material, conventions, dt, counters);
}
void vector_contact_batch(ContactBatch<3>& batch, const NormalLaw& law, const TangentialModel& tangential,
                          const RollingModel& rolling, const CohesionModel& cohesion, const MaterialPair& material,
                          const ContactConventions& conventions, double dt, ContactCounters& counters) {
  HWY_DYNAMIC_DISPATCH(BatchPass3)(batch, law, tangential, rolling, cohesion, material, conventions, dt, counters);
}
const char* vector_target() { return HWY_DYNAMIC_DISPATCH(TargetName)(); }

}  // namespace hopperdem
#endif
