// The vector passes' lanes, per instruction set: the double contact (`Lanes`, with
// contact_model-inl.hpp on it) and the gathers, loads and stores that move particles' rows and
// contacts' histories to and from lanes. Included inside hopperdem::HWY_NAMESPACE's anonymous
// namespace by each file that foreach_target compiles per target (pair_kernel.cpp,
// pair_kernel_mixed.cpp), after <hwy/highway.h> and pair_kernel.hpp, as contact_model-inl.hpp
// is: no include guard.
namespace hn = hwy::HWY_NAMESPACE;
using DF = hn::ScalableTag<double>;
using DI = hn::RebindToSigned<DF>;
using VI = hn::Vec<DI>;

// The contact's arithmetic (contact_model-inl.hpp) on a vector of contacts, of doubles (DF) or,
// in the mixed-precision pass, of floats.
template <class Tag>
struct LanesOf {
  using T = hn::TFromD<Tag>;
  using V = hn::Vec<Tag>;
  using M = hn::Mask<Tag>;
  static HWY_INLINE V set(double x) { return hn::Set(Tag(), static_cast<T>(x)); }
  static HWY_INLINE V zero() { return hn::Zero(Tag()); }
  static HWY_INLINE V sqrt(V x) { return hn::Sqrt(x); }
  static HWY_INLINE V neg(V x) { return hn::Neg(x); }
  static V pow(V x, double p) {  // std::pow lane by lane: no vector twin rounds alike
    return lane_by_lane(x, [p](T v) { return static_cast<T>(std::pow(v, static_cast<T>(p))); });
  }
  static V cbrt(V x) {  // std::cbrt lane by lane, likewise
    return lane_by_lane(x, [](T v) { return std::cbrt(v); });
  }
  template <class F>
  static V lane_by_lane(V x, F f) {
    alignas(64) T lane[HWY_MAX_BYTES / sizeof(T)];
    hn::Store(x, Tag(), lane);
    for (std::size_t k = 0; k < hn::Lanes(Tag()); ++k) lane[k] = f(lane[k]);
    return hn::Load(Tag(), lane);
  }
  static HWY_INLINE V select(M m, V yes, V no) { return hn::IfThenElse(m, yes, no); }
  static HWY_INLINE V when(M m, V x) { return hn::IfThenElseZero(m, x); }
  static HWY_INLINE M both(M a, M b) { return hn::And(a, b); }
  static HWY_INLINE M either(M a, M b) { return hn::Or(a, b); }
  static HWY_INLINE M and_not(M a, M b) { return hn::AndNot(a, b); }
  static HWY_INLINE M negate(M m) { return hn::Not(m); }
  static HWY_INLINE std::uint64_t count(M m) { return hn::CountTrue(Tag(), m); }
};
using Lanes = LanesOf<DF>;
#include "hopperdem/contact/contact_model-inl.hpp"

// The lane counters (a contact_model-inl.hpp's LaneCounters, of lanes of type Tag) added into a
// pass's ContactCounters.
template <class Tag, class Counters>
HWY_INLINE void fold_counters(Tag tag, const Counters& lanes, std::uint64_t contacts, ContactCounters& c) {
  using T = hn::TFromD<Tag>;
  c.contacts += contacts;
  c.sliding += lanes.sliding;
  c.damping_limited += lanes.damping_limited;
  alignas(64) T lane[HWY_MAX_BYTES / sizeof(T)];
  auto fold = [&](hn::Vec<Tag> v, double& into) {
    hn::Store(v, tag, lane);
    for (std::size_t k = 0; k < hn::Lanes(tag); ++k) into = std::max(into, static_cast<double>(lane[k]));
  };
  fold(lanes.largest_overlap, c.largest_overlap);
  fold(lanes.largest_normal, c.largest_normal_force);
  fold(lanes.largest_tangential2, c.largest_tangential_force2);
}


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
// A history of angular quantities (Vec3 in 3D, double in 2D): entries [first, first + lanes)
// whole, or those of `entry` (a partial vector).
template <int D>
HWY_INLINE VSpin<D> load_spins(const Spin<D>* base, std::size_t first, bool whole, VI entry) {
  if constexpr (D == 3) {
    VVec<3> v;
    if (whole) load_consecutive<3>(base + first, v);
    else v = gather_vec<3>(base, hn::Add(hn::Add(entry, entry), entry));
    return v;
  } else {
    return whole ? hn::LoadU(DF(), base + first) : hn::GatherIndex(DF(), base, entry);
  }
}
template <int D>
HWY_INLINE void store_spins(const VSpin<D>& v, Spin<D>* base, std::size_t first, std::size_t count, double (*lane)[HWY_MAX_BYTES / 8]) {
  if constexpr (D == 3) {
    if (count == hn::Lanes(DF())) {
      store_consecutive<3>(v, base + first);
      return;
    }
    for (int k = 0; k < 3; ++k) hn::Store(v.c[k], DF(), lane[k]);
    for (std::size_t m = 0; m < count; ++m) base[first + m] = Vec3{{lane[0][m], lane[1][m], lane[2][m]}};
  } else {
    hn::Store(v, DF(), lane[0]);
    std::copy(lane[0], lane[0] + count, base + first);
  }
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

// A vector's forces on i and torques on i and j, in lanes of type T, for the adding in order.
template <int D, class T>
struct LaneResults {
  static constexpr int kSpin = D == 3 ? 3 : 1;
  static constexpr std::size_t kLanes = HWY_MAX_BYTES / sizeof(T);
  alignas(64) T force[D][kLanes], torque_i[kSpin][kLanes], torque_j[kSpin][kLanes];
};

// Stores a vector of contacts' F on i and T_i = a_i n × F_t + M_r, T_j = a_j n × F_t − M_r
// (M_r where the rolling model gives one), on lanes of tag `d`: the double pass's or, with
// contact_model-inl.hpp's float types (found by argument), the mixed pass's.
template <int D, bool kRolling, class Tag, class Vectors, class Spins, class T>
HWY_INLINE void store_results(Tag d, const Vectors& force_on_i, const Vectors& arm_i, const Vectors& arm_j,
                              const Vectors& tangential, const Spins& rolling_torque, LaneResults<D, T>& out) {
  for (int k = 0; k < D; ++k) hn::Store(force_on_i.c[k], d, out.force[k]);
  auto with_rolling = [&](const Spins& t, bool on_i) -> Spins {
    if constexpr (!kRolling) return t;
    else if constexpr (D == 3) return on_i ? plus(t, rolling_torque) : minus(t, rolling_torque);
    else return on_i ? hn::Add(t, rolling_torque) : hn::Sub(t, rolling_torque);
  };
  const Spins torque_i = with_rolling(torque_cross(arm_i, tangential), true);
  const Spins torque_j = with_rolling(torque_cross(arm_j, tangential), false);
  if constexpr (D == 3) {
    for (int k = 0; k < 3; ++k) {
      hn::Store(torque_i.c[k], d, out.torque_i[k]);
      hn::Store(torque_j.c[k], d, out.torque_j[k]);
    }
  } else {
    hn::Store(torque_i, d, out.torque_i[0]);
    hn::Store(torque_j, d, out.torque_j[0]);
  }
}

// The touching entries of a vector (`bits`: its mask, a bit a lane) added through `sink` in
// list order: F on i, −F on j, and their torques.
template <int D, class T>
HWY_INLINE void add_in_list_order(ForceSink<D>& sink, const PairIndices* pairs, const std::uint8_t* bits,
                                  std::size_t lanes, const LaneResults<D, T>& out) {
  auto add_touching = [&]<bool kOneShare>() {
    for (std::size_t b = 0; b * 8 < lanes; ++b)
      for (unsigned touching = bits[b]; touching; touching &= touching - 1) {
        const std::size_t m = 8 * b + static_cast<std::size_t>(__builtin_ctz(touching));
        Vec<D> f;
        for (int k = 0; k < D; ++k) f[k] = out.force[k][m];
        if constexpr (D == 3) {
          sink.template add<kOneShare>(pairs[m].i, f, Vec3{{out.torque_i[0][m], out.torque_i[1][m], out.torque_i[2][m]}});
          sink.template add<kOneShare>(pairs[m].j, -f, Vec3{{out.torque_j[0][m], out.torque_j[1][m], out.torque_j[2][m]}});
        } else {
          sink.template add<kOneShare>(pairs[m].i, f, out.torque_i[0][m]);
          sink.template add<kOneShare>(pairs[m].j, -f, out.torque_j[0][m]);
        }
      }
  };
  if (sink.first_share) add_touching.template operator()<false>();
  else add_touching.template operator()<true>();
}

// `run(law, tangential, rolling, cohesion)` on the models a pass holds, for the combinations
// that go together (kCombines): each pass's dispatch.
template <int D, class Run>
void with_models(const PairPass<D>& p, Run&& run) {
  std::visit(
      [&]<class Law, class Tangential, class Rolling, class Cohesion>(const Law& law, const Tangential& tangential,
                                                                      const Rolling& rolling, const Cohesion& cohesion) {
        if constexpr (kCombines<Cohesion, Law>) run(law, tangential, rolling, cohesion);
      },
      p.law, p.tangential, p.rolling, p.cohesion);
}
