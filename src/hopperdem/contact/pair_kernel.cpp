// The vector pair pass and wall batches (pair_kernel.hpp). Compiled once per instruction set
// by Highway's foreach_target; each operation below mirrors one of contact_force.hpp and
// normal_laws.hpp in the same order (no fused multiply-adds, std::max's choice on ties),
// which is what keeps the results bit-identical to the scalar reference. A change to the
// contact there must be made here too: the tests VectorPairPass.* compare the two on every
// law and model.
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

namespace hn = hwy::HWY_NAMESPACE;
using DF = hn::ScalableTag<double>;
using DI = hn::RebindToSigned<DF>;
using V = hn::Vec<DF>;
using VI = hn::Vec<DI>;
using M = hn::Mask<DF>;

template <int D>
struct VVec {
  V c[D];
};
// The angular quantity: a vector in 3D, a scalar in 2D.
template <int D>
using VSpin = std::conditional_t<D == 3, VVec<3>, V>;

// std::max(a, b): b if a < b, else a (so a zero's sign and a NaN go as in the scalar code).
HWY_INLINE V max_of(V a, V b) { return hn::IfThenElse(hn::Lt(a, b), b, a); }

template <int D>
HWY_INLINE V dot(const VVec<D>& a, const VVec<D>& b) {
  V s = hn::Zero(DF());  // the scalar dot starts from 0: 0 + (−0) is +0
  for (int k = 0; k < D; ++k) s = hn::Add(s, hn::Mul(a.c[k], b.c[k]));
  return s;
}
template <int D>
HWY_INLINE VVec<D> scaled(const VVec<D>& a, V s) {
  VVec<D> r;
  for (int k = 0; k < D; ++k) r.c[k] = hn::Mul(a.c[k], s);
  return r;
}
template <int D>
HWY_INLINE VVec<D> plus(const VVec<D>& a, const VVec<D>& b) {
  VVec<D> r;
  for (int k = 0; k < D; ++k) r.c[k] = hn::Add(a.c[k], b.c[k]);
  return r;
}
template <int D>
HWY_INLINE VVec<D> minus(const VVec<D>& a, const VVec<D>& b) {
  VVec<D> r;
  for (int k = 0; k < D; ++k) r.c[k] = hn::Sub(a.c[k], b.c[k]);
  return r;
}
template <int D>
HWY_INLINE VVec<D> zeros() {
  VVec<D> r;
  for (int k = 0; k < D; ++k) r.c[k] = hn::Zero(DF());
  return r;
}
template <int D>
HWY_INLINE VVec<D> select(M m, const VVec<D>& yes, const VVec<D>& no) {
  VVec<D> r;
  for (int k = 0; k < D; ++k) r.c[k] = hn::IfThenElse(m, yes.c[k], no.c[k]);
  return r;
}
template <int D>
HWY_INLINE VVec<D> zero_unless(M m, const VVec<D>& a) {
  VVec<D> r;
  for (int k = 0; k < D; ++k) r.c[k] = hn::IfThenElseZero(m, a.c[k]);
  return r;
}
// w × r (math/vec.hpp's cross for an angular quantity and a vector)
HWY_INLINE VVec<3> spin_cross(const VVec<3>& a, const VVec<3>& b) {
  return {{hn::Sub(hn::Mul(a.c[1], b.c[2]), hn::Mul(a.c[2], b.c[1])),
           hn::Sub(hn::Mul(a.c[2], b.c[0]), hn::Mul(a.c[0], b.c[2])),
           hn::Sub(hn::Mul(a.c[0], b.c[1]), hn::Mul(a.c[1], b.c[0]))}};
}
HWY_INLINE VVec<2> spin_cross(V w, const VVec<2>& r) { return {{hn::Mul(hn::Neg(w), r.c[1]), hn::Mul(w, r.c[0])}}; }
// a × b of two vectors, as an angular quantity
HWY_INLINE VVec<3> torque_cross(const VVec<3>& a, const VVec<3>& b) { return spin_cross(a, b); }
HWY_INLINE V torque_cross(const VVec<2>& a, const VVec<2>& b) {
  return hn::Sub(hn::Mul(a.c[0], b.c[1]), hn::Mul(a.c[1], b.c[0]));
}

// --- the normal laws (normal_laws.hpp: response) ---
struct Response {
  V force, stiffness;
};
HWY_INLINE Response response(const HookeLaw& law, V r, V, V sigma, V) {
  const V spring = hn::Set(DF(), law.spring);
  return {hn::Mul(spring, hn::Sub(sigma, r)), spring};
}
HWY_INLINE Response response(const HertzLaw& law, V r, V, V sigma, V reduced_radius) {
  const V overlap = hn::Sub(sigma, r);
  const V root = hn::Sqrt(hn::Mul(reduced_radius, overlap));
  return {hn::Mul(hn::Mul(hn::Set(DF(), 4.0 / 3.0 * law.modulus), root), overlap),
          hn::Mul(hn::Set(DF(), 2.0 * law.modulus), root)};
}
HWY_INLINE Response response(const ContinuousLaw& law, V, V inverse_r, V sigma, V) {
  V x = hn::Mul(sigma, inverse_r), f = hn::Set(DF(), 1.0);  // integer_power, the same squarings
  for (auto n = static_cast<unsigned>(law.exponent + 1.0); n; n >>= 1u) {
    if (n & 1u) f = hn::Mul(f, x);
    x = hn::Mul(x, x);
  }
  return {f, hn::Mul(hn::Mul(hn::Set(DF(), law.exponent + 1.0), f), inverse_r)};
}

// What the contact's lanes count (ContactCounters), kept as vectors until the pass ends.
struct LaneCounters {
  std::uint64_t sliding = 0, damping_limited = 0;
  V largest_overlap, largest_normal, largest_tangential2;
};

// detail::dashpot; a limited dashpot is counted on the lanes `counted`.
struct Dashpot {
  DampingModel model;
  bool limit;
  double dt;
  V operator()(double fraction, V mass, V stiffness, M counted, std::uint64_t& limited) const {
    const DF d;
    V gamma = model == DampingModel::critical_fraction
                  ? hn::Mul(hn::Set(d, 2.0 * fraction), hn::Sqrt(hn::Mul(mass, stiffness)))
              : model == DampingModel::absolute ? hn::Set(d, fraction)
                                                : hn::Mul(hn::Set(d, fraction), mass);
    if (limit) {
      const M over = hn::Gt(hn::Mul(gamma, hn::Set(d, dt)), mass);
      gamma = hn::IfThenElse(over, hn::Div(mass, hn::Set(d, dt)), gamma);
      limited += hn::CountTrue(d, hn::And(over, counted));
    }
    return gamma;
  }
};

// detail::rotate_onto_tangent_plane
template <int D>
HWY_INLINE VVec<D> rotate_onto_tangent_plane(const VVec<D>& displacement, const VVec<D>& normal) {
  const DF d;
  const V stored = dot(displacement, displacement);
  const M nonzero = hn::Gt(stored, hn::Zero(d));
  const VVec<D> projected = minus(displacement, scaled(normal, dot(displacement, normal)));
  const V projected2 = dot(projected, projected);
  const M rescale = hn::And(nonzero, hn::Gt(projected2, hn::Zero(d)));
  const VVec<D> rescaled = scaled(projected, hn::Sqrt(hn::Div(stored, projected2)));
  return select(nonzero, select(rescale, rescaled, projected), displacement);
}

// detail::coulomb_limit
HWY_INLINE V coulomb_limit(const MaterialPair& material, V elastic, V total, CoulombCap cap) {
  return hn::Mul(hn::Set(DF(), material.friction), max_of(cap == CoulombCap::total ? total : elastic, hn::Zero(DF())));
}

template <int D>
struct TangentialLanes {
  VVec<D> normal, velocity;
  V elastic, total, overlap, normal_stiffness, mass;
  M counted;  // the lanes whose contacts this pass counts (ContactCounters)
};

// Both models' first step: δ_t rotated onto the tangent plane and advanced by v_t Δt.
template <int D>
HWY_INLINE VVec<D> advanced(const VVec<D>& displacement, const TangentialLanes<D>& c, double dt) {
  return plus(rotate_onto_tangent_plane(displacement, c.normal), scaled(c.velocity, hn::Set(DF(), dt)));
}

// mindlin_tangential_force
template <int D>
HWY_INLINE VVec<D> tangential_force(const MindlinTangential&, VVec<D>& displacement, const TangentialLanes<D>& c,
                                    const MaterialPair& material, const ContactConventions& conventions,
                                    const Dashpot& dashpot, LaneCounters& counters) {
  const DF d;
  const V zero = hn::Zero(d);
  displacement = advanced(displacement, c, dashpot.dt);
  const V limit = hn::Mul(hn::Set(d, material.displacement_ratio), c.overlap);
  const M no_limit = hn::Le(limit, zero);
  displacement = select(no_limit, zeros<D>(), displacement);
  if (material.friction <= 0.0) return zeros<D>();
  const M live = hn::AndNot(no_limit, c.counted);  // the lanes the scalar code goes on with
  const V inverse_limit = hn::Div(hn::Set(d, 1.0), limit);
  const V magnitude2 = dot(displacement, displacement);
  const V magnitude = hn::Sqrt(magnitude2);
  const V inverse_magnitude = hn::IfThenElseZero(hn::Gt(magnitude2, zero), hn::Div(hn::Set(d, 1.0), magnitude));
  const M sliding = hn::Gt(magnitude2, hn::Mul(limit, limit));
  displacement = select(sliding, scaled(displacement, hn::Mul(limit, inverse_magnitude)), displacement);
  const V used = hn::IfThenElse(sliding, limit, magnitude);
  const V inverse_used = hn::IfThenElse(sliding, inverse_limit, inverse_magnitude);
  counters.sliding += hn::CountTrue(d, hn::And(sliding, live));
  const V remaining = max_of(hn::Sub(hn::Set(d, 1.0), hn::Mul(used, inverse_limit)), zero);
  const V root = hn::Sqrt(remaining);
  const V coefficient = hn::Mul(hn::Mul(hn::Mul(hn::Set(d, -material.friction), c.elastic),
                                        hn::Sub(hn::Set(d, 1.0), hn::Mul(remaining, root))),
                                inverse_used);
  VVec<D> force = scaled(displacement, coefficient);
  const V initial_stiffness = hn::Mul(hn::Mul(hn::Set(d, 1.5 * material.friction), c.elastic), inverse_limit);
  const V stiffness =
      conventions.tangential_slope == DampingSlope::initial ? initial_stiffness : hn::Mul(initial_stiffness, root);
  force = minus(force, scaled(c.velocity, dashpot(material.tangential_damping, c.mass, stiffness, live,
                                                  counters.damping_limited)));
  const V cap = coulomb_limit(material, c.elastic, c.total, conventions.coulomb_cap);
  const V force2 = dot(force, force);
  force = select(hn::Gt(force2, hn::Mul(cap, cap)), scaled(force, hn::Div(cap, hn::Sqrt(force2))), force);
  return zero_unless(hn::Not(no_limit), force);
}

// linear_tangential_force
template <int D>
HWY_INLINE VVec<D> tangential_force(const LinearTangential&, VVec<D>& displacement, const TangentialLanes<D>& c,
                                    const MaterialPair& material, const ContactConventions& conventions,
                                    const Dashpot& dashpot, LaneCounters& counters) {
  const DF d;
  const V zero = hn::Zero(d);
  displacement = advanced(displacement, c, dashpot.dt);
  const V stiffness = material.tangential_stiffness > 0.0 ? hn::Set(d, material.tangential_stiffness)
                                                          : hn::Mul(hn::Set(d, 2.0 / 7.0), c.normal_stiffness);
  const M no_spring = hn::Le(stiffness, zero);
  const M live = hn::AndNot(no_spring, c.counted);
  const V gamma = dashpot(material.tangential_damping, c.mass, stiffness, live, counters.damping_limited);
  VVec<D> force = minus(scaled(displacement, hn::Neg(stiffness)), scaled(c.velocity, gamma));
  const V cap = coulomb_limit(material, c.elastic, c.total, conventions.coulomb_cap);
  const V force2 = dot(force, force);
  const M sliding = hn::Gt(force2, hn::Mul(cap, cap));
  const V scale = hn::Div(cap, hn::Sqrt(force2));
  const VVec<D> dashpot_displacement = scaled(c.velocity, hn::Div(gamma, stiffness));
  displacement = select(sliding, minus(scaled(plus(displacement, dashpot_displacement), scale), dashpot_displacement),
                        displacement);
  force = select(sliding, scaled(force, scale), force);
  counters.sliding += hn::CountTrue(d, hn::And(sliding, live));
  displacement = select(no_spring, zeros<D>(), displacement);
  return select(no_spring, zeros<D>(), force);
}

// A vector of contacts as contact_force sees one (ContactGeometry), and what it gives.
template <int D>
struct GeometryLanes {
  VVec<D> normal, relative_velocity;
  V separation, inverse_separation, sigma, reduced_radius, cutoff, mass;
  // the lanes that hold a contact this pass counts: one in the list's range that touches, and
  // of a pair straddling two ranks only on the rank of its lower id's particle
  M counted;
};
template <int D>
struct ForceLanes {  // ContactResult
  VVec<D> force_on_i, tangential;
  V elastic_normal, total_normal, normal_stiffness;
};

// contact_force: the normal force, its damping, the tangential force; counted on the lanes `counted`.
template <int D, class Law, class Tangential>
HWY_INLINE ForceLanes<D> contact_lanes(const Law& law, const Tangential& tangential, const GeometryLanes<D>& g,
                                       VVec<D>& displacement, const MaterialPair& material,
                                       const ContactConventions& conventions, const Dashpot& dashpot,
                                       LaneCounters& counters) {
  const DF d;
  const Response normal_response = response(law, g.separation, g.inverse_separation, g.sigma, g.reduced_radius);
  const V approach_speed = dot(g.relative_velocity, g.normal);
  const V damping = dashpot(material.normal_damping, g.mass, normal_response.stiffness, g.counted,
                            counters.damping_limited);
  V total = hn::Add(normal_response.force, hn::Mul(damping, approach_speed));
  if (conventions.no_attraction) total = max_of(total, hn::Zero(d));
  const VVec<D> tangential_velocity = minus(g.relative_velocity, scaled(g.normal, approach_speed));
  const TangentialLanes<D> lanes_in{g.normal,
                                    tangential_velocity,
                                    normal_response.force,
                                    total,
                                    hn::Sub(g.cutoff, g.separation),
                                    normal_response.stiffness,
                                    g.mass,
                                    g.counted};
  const VVec<D> tangential_force_i =
      tangential_force(tangential, displacement, lanes_in, material, conventions, dashpot, counters);
  counters.largest_overlap =
      max_of(counters.largest_overlap, hn::IfThenElseZero(g.counted, hn::Sub(g.sigma, g.separation)));
  counters.largest_normal = max_of(counters.largest_normal, hn::IfThenElseZero(g.counted, normal_response.force));
  counters.largest_tangential2 =
      max_of(counters.largest_tangential2, hn::IfThenElseZero(g.counted, dot(tangential_force_i, tangential_force_i)));
  return {minus(tangential_force_i, scaled(g.normal, total)), tangential_force_i, normal_response.force, total,
          normal_response.stiffness};
}

// The lane counters added into a pass's ContactCounters.
HWY_INLINE void fold_counters(const LaneCounters& lanes, std::uint64_t contacts, ContactCounters& c) {
  const DF d;
  c.contacts += contacts;
  c.sliding += lanes.sliding;
  c.damping_limited += lanes.damping_limited;
  alignas(64) double lane[HWY_MAX_BYTES / sizeof(double)];
  auto fold = [&](V v, double& into) {
    hn::Store(v, d, lane);
    for (std::size_t k = 0; k < hn::Lanes(d); ++k) into = std::max(into, lane[k]);
  };
  fold(lanes.largest_overlap, c.largest_overlap);
  fold(lanes.largest_normal, c.largest_normal_force);
  fold(lanes.largest_tangential2, c.largest_tangential_force2);
}

template <int D>
struct Results {  // a vector's contacts, for the adding in order
  static constexpr int kSpin = D == 3 ? 3 : 1;
  alignas(64) double force[D][HWY_MAX_BYTES / 8], torque_i[kSpin][HWY_MAX_BYTES / 8],
      torque_j[kSpin][HWY_MAX_BYTES / 8], history[D][HWY_MAX_BYTES / 8];
};

template <int D>
HWY_INLINE VVec<D> gather_vec(const Vec<D>* base, VI slot_times_d) {
  VVec<D> r;
  for (int k = 0; k < D; ++k)
    r.c[k] = hn::GatherIndex(DF(), base[0].c.data(), hn::Add(slot_times_d, hn::Set(DI(), k)));
  return r;
}
// A whole vector of consecutive Vec<D> (a history's rows) to and from lanes.
template <int D>
HWY_INLINE void load_consecutive(const Vec<D>* rows, VVec<D>& v) {
  if constexpr (D == 3) hn::LoadInterleaved3(DF(), rows[0].c.data(), v.c[0], v.c[1], v.c[2]);
  else hn::LoadInterleaved2(DF(), rows[0].c.data(), v.c[0], v.c[1]);
}
template <int D>
HWY_INLINE void store_consecutive(const VVec<D>& v, Vec<D>* rows) {
  if constexpr (D == 3) hn::StoreInterleaved3(v.c[0], v.c[1], v.c[2], DF(), rows[0].c.data());
  else hn::StoreInterleaved2(v.c[0], v.c[1], DF(), rows[0].c.data());
}
template <int D>
HWY_INLINE VI times_d(VI slot) {
  if constexpr (D == 3) return hn::Add(hn::Add(slot, slot), slot);
  else return hn::Add(slot, slot);
}

// A row (ParticleRows: four doubles from `offset`) of each lane's particle, as four vectors.
struct RowLanes {
  V c[4];
};
HWY_INLINE RowLanes row_lanes(const ParticleRows* rows, VI slot, int offset) {
  RowLanes out;
#if HWY_ARCH_X86 && HWY_TARGET <= HWY_AVX3
  // Eight rows loaded whole, two to a register, and transposed (4 unpacks, 4 permutes).
  alignas(64) std::int64_t slots[8];
  hn::Store(slot, DI(), slots);
  auto two = [&](int a) {
    return _mm512_insertf64x4(_mm512_castpd256_pd512(_mm256_load_pd(rows[slots[a]].c + offset)),
                              _mm256_load_pd(rows[slots[a + 1]].c + offset), 1);
  };
  const __m512d r01 = two(0), r23 = two(2), r45 = two(4), r67 = two(6);
  const __m512d even_a = _mm512_unpacklo_pd(r01, r23), odd_a = _mm512_unpackhi_pd(r01, r23);
  const __m512d even_b = _mm512_unpacklo_pd(r45, r67), odd_b = _mm512_unpackhi_pd(r45, r67);
  const __m512i first = _mm512_setr_epi64(0, 4, 1, 5, 8, 12, 9, 13), second = _mm512_setr_epi64(2, 6, 3, 7, 10, 14, 11, 15);
  out.c[0] = V{_mm512_permutex2var_pd(even_a, first, even_b)};
  out.c[1] = V{_mm512_permutex2var_pd(odd_a, first, odd_b)};
  out.c[2] = V{_mm512_permutex2var_pd(even_a, second, even_b)};
  out.c[3] = V{_mm512_permutex2var_pd(odd_a, second, odd_b)};
#else
  const VI at = hn::Add(hn::ShiftLeft<3>(slot), hn::ShiftLeft<2>(slot));  // 12 doubles a row
  for (int k = 0; k < 4; ++k) out.c[k] = hn::GatherIndex(DF(), rows[0].c + offset + k, at);
#endif
  return out;
}
template <int D>
HWY_INLINE VVec<D> first_of(const RowLanes& row) {
  VVec<D> r;
  for (int k = 0; k < D; ++k) r.c[k] = row.c[k];
  return r;
}
template <int D>
HWY_INLINE VSpin<D> spin_of(const RowLanes& row) {
  if constexpr (D == 3) return first_of<3>(row);
  else return row.c[0];
}

template <int D, class Law, class Tangential>
void pass(const PairPass<D>& p, const Law& law, const Tangential& tangential) {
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
  Results<D> out;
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
    const M valid = hn::And(in_range, hn::Lt(r2, hn::Mul(cutoff, cutoff)));  // in contact
    if (hn::AllFalse(d, valid)) {  // none touches: their histories are deleted (SPEC §3.3)
      std::fill(p.history + first, p.history + first + count, Vec<D>{});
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
    const VVec<D> velocity_i =
        plus(first_of<D>(motion_i), spin_cross(spin_of<D>(row_lanes(p.rows, i, ParticleRows::kSpin)), arm_i));
    const VVec<D> velocity_j =
        minus(first_of<D>(motion_j), spin_cross(spin_of<D>(row_lanes(p.rows, j, ParticleRows::kSpin)), arm_j));
    const V reduced_radius = hn::Mul(hn::Mul(hn::Mul(hn::Set(d, 0.5), diameter_i), diameter_j), inverse_sum);
    const V mass = hn::Div(hn::Set(d, 1.0), hn::Add(motion_i.c[D], motion_j.c[D]));
    const VVec<D> relative_velocity = minus(velocity_i, velocity_j);

    // A pair with a ghost (the other rank's particle) is counted where its lower id is owned.
    const M counted = hn::And(valid, hn::RebindMask(d, hn::Lt(i, hn::Set(di, first_ghost))));
    contacts += hn::CountTrue(d, counted);
    const GeometryLanes<D> geometry{normal, relative_velocity, r, inverse_r, sigma, reduced_radius, cutoff, mass, counted};
    VVec<D> displacement;
    if (count == lanes) load_consecutive<D>(p.history + first, displacement);
    else displacement = gather_vec<D>(p.history, times_d<D>(entry));
    const ForceLanes<D> contact =
        contact_lanes(law, tangential, geometry, displacement, material, conventions, dashpot, counters);
    const VVec<D>&force_on_i = contact.force_on_i, &tangential_force_i = contact.tangential;
    displacement = zero_unless(valid, displacement);  // those not touching: deleted
    if (count == lanes) {
      store_consecutive<D>(displacement, p.history + first);
    } else {  // the last, partial vector: through the lanes' buffer
      for (int k = 0; k < D; ++k) hn::Store(displacement.c[k], d, out.history[k]);
      for (std::size_t m = 0; m < count; ++m)
        for (int k = 0; k < D; ++k) p.history[first + m][k] = out.history[k][m];
    }
    for (int k = 0; k < D; ++k) hn::Store(force_on_i.c[k], d, out.force[k]);
    if constexpr (D == 3) {
      const VVec<3> ti = torque_cross(arm_i, tangential_force_i), tj = torque_cross(arm_j, tangential_force_i);
      for (int k = 0; k < 3; ++k) {
        hn::Store(ti.c[k], d, out.torque_i[k]);
        hn::Store(tj.c[k], d, out.torque_j[k]);
      }
    } else {
      hn::Store(torque_cross(arm_i, tangential_force_i), d, out.torque_i[0]);
      hn::Store(torque_cross(arm_j, tangential_force_i), d, out.torque_j[0]);
    }

    // The touching ones' forces added in list order.
    std::uint8_t bits[HWY_MAX_BYTES / 64 + 1] = {};
    hn::StoreMaskBits(d, valid, bits);
    auto add_touching = [&]<bool kOneShare>() {
      for (std::size_t b = 0; b * 8 < lanes; ++b)
        for (unsigned touching = bits[b]; touching; touching &= touching - 1) {
          const std::size_t m = 8 * b + static_cast<std::size_t>(__builtin_ctz(touching));
          const std::uint32_t pi = p.pairs[first + m].i, pj = p.pairs[first + m].j;
          Vec<D> f;
          for (int k = 0; k < D; ++k) f[k] = out.force[k][m];
          if constexpr (D == 3) {
            sink.template add<kOneShare>(pi, f, Vec3{{out.torque_i[0][m], out.torque_i[1][m], out.torque_i[2][m]}});
            sink.template add<kOneShare>(pj, -f, Vec3{{out.torque_j[0][m], out.torque_j[1][m], out.torque_j[2][m]}});
          } else {
            sink.template add<kOneShare>(pi, f, out.torque_i[0][m]);
            sink.template add<kOneShare>(pj, -f, out.torque_j[0][m]);
          }
        }
    };
    if (sink.first_share) add_touching.template operator()<false>();
    else add_touching.template operator()<true>();
  }

  fold_counters(counters, contacts, *p.counters);
}

template <int D, class Law, class Tangential>
void batch_pass(ContactBatch<D>& b, const Law& law, const Tangential& tangential, const MaterialPair& material,
                const ContactConventions& conventions, double dt, ContactCounters& into) {
  static_assert(ContactBatch<D>::kCapacity % (HWY_MAX_BYTES / sizeof(double)) == 0);
  const DF d;
  const std::size_t lanes = hn::Lanes(d);
  const Dashpot dashpot{conventions.damping, conventions.limit_damping, dt};
  LaneCounters counters{0, 0, hn::Zero(d), hn::Zero(d), hn::Zero(d)};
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
    const ForceLanes<D> f = contact_lanes(law, tangential, g, displacement, material, conventions, dashpot, counters);
    for (int k = 0; k < D; ++k) {
      hn::Store(displacement.c[k], d, b.displacement[k] + m);
      hn::Store(f.force_on_i.c[k], d, b.force_on_i[k] + m);
      hn::Store(f.tangential.c[k], d, b.tangential[k] + m);
    }
    hn::Store(f.elastic_normal, d, b.elastic_normal + m);
    hn::Store(f.total_normal, d, b.total_normal + m);
    hn::Store(f.normal_stiffness, d, b.normal_stiffness + m);
  }
  fold_counters(counters, b.count, into);
}

template <int D>
void dispatch(const PairPass<D>& p) {
  std::visit([&](const auto& law, const auto& tangential) { pass<D>(p, law, tangential); }, p.law, p.tangential);
}

}  // namespace

void PairPass2(const PairPass<2>& p) { dispatch<2>(p); }
void PairPass3(const PairPass<3>& p) { dispatch<3>(p); }
template <int D>
void BatchPass(ContactBatch<D>& b, const NormalLaw& law, const TangentialModel& tangential,
               const MaterialPair& material, const ContactConventions& conventions, double dt, ContactCounters& c) {
  std::visit([&](const auto& l, const auto& t) { batch_pass<D>(b, l, t, material, conventions, dt, c); }, law,
             tangential);
}
void BatchPass2(ContactBatch<2>& b, const NormalLaw& law, const TangentialModel& tangential,
                const MaterialPair& material, const ContactConventions& conventions, double dt, ContactCounters& c) {
  BatchPass<2>(b, law, tangential, material, conventions, dt, c);
}
void BatchPass3(ContactBatch<3>& b, const NormalLaw& law, const TangentialModel& tangential,
                const MaterialPair& material, const ContactConventions& conventions, double dt, ContactCounters& c) {
  BatchPass<3>(b, law, tangential, material, conventions, dt, c);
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

bool vector_pass_covers(const NormalLaw& law) {
  const auto* ci = std::get_if<ContinuousLaw>(&law);
  if (!ci) return true;
  const double power = ci->exponent + 1.0;
  return power == std::floor(power) && power <= 1024.0;  // as ContinuousLaw::force
}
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
                          const MaterialPair& material, const ContactConventions& conventions, double dt,
                          ContactCounters& counters) {
  HWY_DYNAMIC_DISPATCH(BatchPass2)(batch, law, tangential, material, conventions, dt, counters);
}
void vector_contact_batch(ContactBatch<3>& batch, const NormalLaw& law, const TangentialModel& tangential,
                          const MaterialPair& material, const ContactConventions& conventions, double dt,
                          ContactCounters& counters) {
  HWY_DYNAMIC_DISPATCH(BatchPass3)(batch, law, tangential, material, conventions, dt, counters);
}
const char* vector_target() { return HWY_DYNAMIC_DISPATCH(TargetName)(); }

}  // namespace hopperdem
#endif
