// The mixed-precision pair pass (simulation.precision = "mixed", pair_kernel.hpp): the double
// pass's loop (pair_kernel.cpp) with the contact on float lanes, twice as many to a vector.
//   - A pair's separation is found in double from the double positions and rounded once, so an
//     overlap keeps float's precision relative to σ however far from the origin the pair is.
//   - The particles' rows are the double pass's (ParticleRows), rounded as they are loaded:
//     loaded whole and transposed, they cost less than gathers from rows of floats (measured
//     with bench_kernels' BM_PairPass).
//   - The histories stay stored in double (checkpoints, ghosts and the list's carry-over are
//     the double run's) and are rounded to float as they are loaded.
//   - The forces are added to the particles' double sums in list order, as in the double pass:
//     the same bits on any thread count.
// The contact is contact_model-inl.hpp's, included here a second time on float lanes: every
// model, written once, runs in both precisions.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "hopperdem/contact/pair_kernel_mixed.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include <algorithm>
#include <bit>
#include <climits>
#include <cmath>

#include "hopperdem/contact/pair_kernel.hpp"

HWY_BEFORE_NAMESPACE();
namespace hopperdem::HWY_NAMESPACE {
namespace {

#include "hopperdem/contact/pair_lanes-inl.hpp"

// Float lanes: twice DF's, each vector of them met in double as two halves (DH); on the scalar
// target, one lane of each.
#if HWY_TARGET == HWY_SCALAR
using DS = hn::Rebind<float, DF>;
#else
using DS = hn::Repartition<float, DF>;
#endif
using DH = hn::Rebind<float, DF>;
using DI32 = hn::RebindToSigned<DS>;
using DU32 = hn::RebindToUnsigned<DS>;
using VI32 = hn::Vec<DI32>;
using VD = V;                           // a vector of doubles
template <int D>
using VVecD = VVec<D>;
template <int D>
HWY_INLINE VVecD<D> separation_of(const RowLanes& i, const RowLanes& j) {
  return minus(first_of<D>(j), first_of<D>(i));
}
template <int D>
HWY_INLINE VD norm2_of(const VVecD<D>& a) {
  return dot(a, a);
}

namespace single {
using Lanes = LanesOf<DS>;
#include "hopperdem/contact/contact_model-inl.hpp"

// Two vectors of doubles (lanes [0, N) and [N, 2N)) rounded into one of floats, and back; the
// particle slots of each half's lanes.
#if HWY_TARGET == HWY_SCALAR
constexpr bool kHalves = false;
HWY_INLINE V rounded(VD lower, VD) { return hn::DemoteTo(DS(), lower); }
HWY_INLINE VD widened(V v, bool) { return hn::PromoteTo(DF(), v); }
HWY_INLINE VI slots_of(VI32 slots, bool) { return hn::PromoteTo(DI(), slots); }
#else
constexpr bool kHalves = true;
HWY_INLINE V rounded(VD lower, VD upper) { return hn::Combine(DS(), hn::DemoteTo(DH(), upper), hn::DemoteTo(DH(), lower)); }
HWY_INLINE VD widened(V v, bool upper) {
  return hn::PromoteTo(DF(), upper ? hn::UpperHalf(DH(), v) : hn::LowerHalf(DH(), v));
}
HWY_INLINE VI slots_of(VI32 slots, bool upper) {
  const hn::Half<DI32> half;
  return hn::PromoteTo(DI(), upper ? hn::UpperHalf(half, slots) : hn::LowerHalf(half, slots));
}
#endif
template <int D>
HWY_INLINE VVec<D> rounded(const VVecD<D>& lower, const VVecD<D>& upper) {
  VVec<D> r;
  for (int k = 0; k < D; ++k) r.c[k] = rounded(lower.c[k], upper.c[k]);
  return r;
}
template <int D>
HWY_INLINE VVecD<D> widened(const VVec<D>& v, bool upper) {
  VVecD<D> r;
  for (int k = 0; k < D; ++k) r.c[k] = widened(v.c[k], upper);
  return r;
}
// A row's angular velocity (Vec3 in 3D, the first of the row in 2D), rounded.
template <int D>
HWY_INLINE VSpin<D> rounded_spin(const RowLanes& lower, const RowLanes& upper) {
  if constexpr (D == 3) return rounded<3>(first_of<3>(lower), first_of<3>(upper));
  else return rounded(lower.c[0], upper.c[0]);
}
// A vector's histories (consecutive entries) to and from float lanes, half a vector at a time.
template <int D>
HWY_INLINE VVec<D> load_rounded(const Vec<D>* rows) {
  VVecD<D> lower, upper;
  load_consecutive<D>(rows, lower);
  if constexpr (kHalves) load_consecutive<D>(rows + hn::Lanes(DF()), upper);
  return rounded<D>(lower, upper);
}
template <int D>
HWY_INLINE void store_widened(const VVec<D>& v, Vec<D>* rows) {
  store_consecutive<D>(widened<D>(v, false), rows);
  if constexpr (kHalves) store_consecutive<D>(widened<D>(v, true), rows + hn::Lanes(DF()));
}
HWY_INLINE V load_rounded(const double* values) {
  const VD lower = hn::LoadU(DF(), values);
  return rounded(lower, kHalves ? hn::LoadU(DF(), values + hn::Lanes(DF())) : lower);
}
HWY_INLINE void store_widened(V v, double* values) {
  hn::StoreU(widened(v, false), DF(), values);
  if constexpr (kHalves) hn::StoreU(widened(v, true), DF(), values + hn::Lanes(DF()));
}

constexpr std::size_t kMaxLanes = HWY_MAX_BYTES / sizeof(float);

// The last, partial vector's entries, padded to a whole one by repeating the last entry (the
// padding's results are not used), so that it loads and stores as the others do.
template <int D>
struct Staging {
  PairIndices pairs[kMaxLanes];
  Vec<D> history[kMaxLanes];
  Spin<D> rolling[kMaxLanes];
  double bond[kMaxLanes];
  void take(const PairPass<D>& p, std::size_t first, std::size_t count, std::size_t lanes, bool rolling_history,
            bool bonds) {
    for (std::size_t m = 0; m < lanes; ++m) {
      const std::size_t from = first + std::min(m, count - 1);
      pairs[m] = p.pairs[from];
      history[m] = p.history[from];
      if (rolling_history) rolling[m] = p.rolling_history[from];
      if (bonds) bond[m] = p.bond[from];
    }
  }
  void give_back(const PairPass<D>& p, std::size_t first, std::size_t count, bool rolling_history, bool bonds) const {
    std::copy(history, history + count, p.history + first);
    if (rolling_history) std::copy(rolling, rolling + count, p.rolling_history + first);
    if (bonds) std::copy(bond, bond + count, p.bond + first);
  }
};

template <int D, class Law, class Tangential, class Rolling, class Cohesion>
void pass(const PairPass<D>& p, const Law& law, const Tangential& tangential, const Rolling& rolling,
          const Cohesion& cohesion) {
  const DS d;
  const DI32 di;
  const DU32 du;
  const std::size_t lanes = hn::Lanes(d);
  const MaterialPair& material = p.material;
  const ContactConventions& conventions = p.conventions;
  const Dashpot dashpot{conventions.damping, conventions.limit_damping, p.dt};
  const bool by_ratio = conventions.lever_arm == LeverArm::diameter_ratio;
  LaneCounters counters{0, 0, hn::Zero(d), hn::Zero(d), hn::Zero(d)};
  std::uint64_t contacts = 0;
  LaneResults<D, float> out;
  Staging<D> staged;
  ForceSink<D> sink = p.sink;
  static_assert(sizeof(PairIndices) == 2 * sizeof(std::uint32_t) && std::endian::native == std::endian::little);
  const auto first_ghost = static_cast<std::int32_t>(std::min<std::size_t>(p.first_ghost, INT32_MAX));

  for (std::size_t first = p.begin; first < p.end; first += lanes) {
    const std::size_t count = std::min(lanes, p.end - first);
    const bool whole = count == lanes;
    if (!whole) staged.take(p, first, count, lanes, Rolling::kHistory, Cohesion::kBond);
    const PairIndices* pairs = whole ? p.pairs + first : staged.pairs;
    Vec<D>* history = whole ? p.history + first : staged.history;
    // (the rolling histories and bonds only where the models keep them: else no array)
    Spin<D>* rolling_history = !Rolling::kHistory ? nullptr : whole ? p.rolling_history + first : staged.rolling;
    double* bonds = !Cohesion::kBond ? nullptr : whole ? p.bond + first : staged.bond;
    const M in_range = hn::FirstN(d, count);
    hn::Vec<DU32> iu, ju;
    hn::LoadInterleaved2(du, reinterpret_cast<const std::uint32_t*>(pairs), iu, ju);
    const auto i = hn::BitCast(di, iu), j = hn::BitCast(di, ju);

    // The separation in double, half a vector at a time, then rounded.
    const VI i_lower = slots_of(i, false), i_upper = slots_of(i, true);
    const VI j_lower = slots_of(j, false), j_upper = slots_of(j, true);
    const RowLanes place_il = row_lanes(p.rows, i_lower, ParticleRows::kPosition),
                   place_iu = row_lanes(p.rows, i_upper, ParticleRows::kPosition);
    const RowLanes place_jl = row_lanes(p.rows, j_lower, ParticleRows::kPosition),
                   place_ju = row_lanes(p.rows, j_upper, ParticleRows::kPosition);
    const VVecD<D> separation_lower = separation_of<D>(place_il, place_jl);
    const VVecD<D> separation_upper = separation_of<D>(place_iu, place_ju);
    const VVec<D> separation_vector = rounded<D>(separation_lower, separation_upper);
    const V r2 = rounded(norm2_of<D>(separation_lower), norm2_of<D>(separation_upper));
    const V diameter_i = rounded(place_il.c[D], place_iu.c[D]), diameter_j = rounded(place_jl.c[D], place_ju.c[D]);
    const V diameter_sum = hn::Add(diameter_i, diameter_j);
    const V sigma = hn::Mul(hn::Set(d, 0.5f), diameter_sum);
    const V cutoff = hn::Mul(Lanes::set(p.cutoff_ratio), sigma);
    M valid = hn::And(in_range, hn::Lt(r2, hn::Mul(cutoff, cutoff)));  // in contact
    V bond = hn::Zero(d);
    if constexpr (Cohesion::kBond) {
      bond = load_rounded(bonds);
      valid = hn::Or(valid, hn::And(in_range, hn::Gt(bond, hn::Zero(d))));
    }
    if (hn::AllFalse(d, valid)) {  // none touches: their histories are deleted (SPEC §3.3)
      std::fill(p.history + first, p.history + first + count, Vec<D>{});
      if constexpr (Rolling::kHistory) std::fill(p.rolling_history + first, p.rolling_history + first + count, Spin<D>{});
      if constexpr (Cohesion::kBond) std::fill(p.bond + first, p.bond + first + count, 0.0);
      continue;
    }

    // The contacts, as the double pass finds them.
    const V r = hn::Sqrt(r2);
    const V one = hn::Set(d, 1.0f), half = hn::Set(d, 0.5f);
    const V inverse_r = hn::Div(one, r);
    const VVec<D> normal = scaled(separation_vector, inverse_r);
    const V inverse_sum = hn::Div(one, diameter_sum);
    const V lever_i = by_ratio ? hn::Mul(hn::Mul(r, diameter_i), inverse_sum) : hn::Mul(half, diameter_i);
    const V lever_j = by_ratio ? hn::Sub(r, lever_i) : hn::Mul(half, diameter_j);
    const VVec<D> arm_i = scaled(normal, lever_i), arm_j = scaled(normal, lever_j);
    // The velocities (with the inverse masses) and spins, rounded.
    const RowLanes motion_il = row_lanes(p.rows, i_lower, ParticleRows::kVelocity),
                   motion_iu = row_lanes(p.rows, i_upper, ParticleRows::kVelocity);
    const RowLanes motion_jl = row_lanes(p.rows, j_lower, ParticleRows::kVelocity),
                   motion_ju = row_lanes(p.rows, j_upper, ParticleRows::kVelocity);
    const VVec<D> motion_i = rounded<D>(first_of<D>(motion_il), first_of<D>(motion_iu));
    const VVec<D> motion_j = rounded<D>(first_of<D>(motion_jl), first_of<D>(motion_ju));
    const V inverse_mass_i = rounded(motion_il.c[D], motion_iu.c[D]);
    const V inverse_mass_j = rounded(motion_jl.c[D], motion_ju.c[D]);
    const VSpin<D> spin_i = rounded_spin<D>(row_lanes(p.rows, i_lower, ParticleRows::kSpin),
                                         row_lanes(p.rows, i_upper, ParticleRows::kSpin));
    const VSpin<D> spin_j = rounded_spin<D>(row_lanes(p.rows, j_lower, ParticleRows::kSpin),
                                         row_lanes(p.rows, j_upper, ParticleRows::kSpin));
    const VVec<D> velocity_i = plus(motion_i, spin_cross(spin_i, arm_i));
    const VVec<D> velocity_j = minus(motion_j, spin_cross(spin_j, arm_j));
    const V reduced_radius = hn::Mul(hn::Mul(hn::Mul(half, diameter_i), diameter_j), inverse_sum);
    const V mass = hn::Div(one, hn::Add(inverse_mass_i, inverse_mass_j));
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
      const V di2 = hn::Mul(diameter_i, diameter_i), dj2 = hn::Mul(diameter_j, diameter_j);
      geometry.rolling_inertia =
          hn::Div(hn::Mul(di2, dj2), hn::Add(hn::Mul(dj2, inverse_mass_i), hn::Mul(di2, inverse_mass_j)));
      if constexpr (Rolling::kHistory) {
        if constexpr (D == 3) rolling_spring = load_rounded<3>(rolling_history);
        else rolling_spring = load_rounded(rolling_history);
      }
    }
    VVec<D> displacement = load_rounded<D>(history);
    const ForceLanes<D> contact = contact_lanes(law, tangential, rolling, cohesion, geometry, displacement,
                                                rolling_spring, bond, material, conventions, dashpot, counters);
    const VVec<D>&force_on_i = contact.force_on_i, &tangential_force_i = contact.tangential;
    if constexpr (Cohesion::kBond) {  // those whose bond broke have ended (their bond is 0)
      valid = hn::And(valid, hn::Gt(bond, hn::Zero(d)));
      store_widened(bond, bonds);
    }
    contacts += hn::CountTrue(d, hn::And(valid, owned_i));
    store_widened<D>(zero_unless(valid, displacement), history);  // those not touching: deleted
    if constexpr (Rolling::kHistory) {
      if constexpr (D == 3) store_widened<3>(zero_unless(valid, rolling_spring), rolling_history);
      else store_widened(hn::IfThenElseZero(valid, rolling_spring), rolling_history);
    }
    if (!whole) staged.give_back(p, first, count, Rolling::kHistory, Cohesion::kBond);
    store_results<D, Rolling::kTorque>(d, force_on_i, arm_i, arm_j, tangential_force_i, contact.rolling_torque, out);
    // The touching ones' forces added to the double sums in list order.
    std::uint8_t bits[kMaxLanes / 8 + 1] = {};
    hn::StoreMaskBits(d, valid, bits);
    add_in_list_order(sink, pairs, bits, lanes, out);
  }

  fold_counters(d, counters, contacts, *p.counters);
}

template <int D>
void dispatch(const PairPass<D>& p) {
  with_models(p, [&](const auto&... models) { pass<D>(p, models...); });
}

}  // namespace single
}  // namespace

void MixedPairPass2(const PairPass<2>& p) { single::dispatch<2>(p); }
void MixedPairPass3(const PairPass<3>& p) { single::dispatch<3>(p); }

}  // namespace hopperdem::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace hopperdem {

HWY_EXPORT(MixedPairPass2);
HWY_EXPORT(MixedPairPass3);

void mixed_pair_pass(const PairPass<2>& pass) { HWY_DYNAMIC_DISPATCH(MixedPairPass2)(pass); }
void mixed_pair_pass(const PairPass<3>& pass) { HWY_DYNAMIC_DISPATCH(MixedPairPass3)(pass); }

}  // namespace hopperdem
#endif
