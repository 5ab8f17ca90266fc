// The contact of SPEC §3, written once for every lane type: geometry → elastic normal force
// (the law's `response`) → normal damping → no-attraction clamp → tangential force with memory
// → damping → Coulomb cap, a rolling torque beside it, and a cohesion model's attraction in
// place of the law's response alone. The scalar reference and the vector pass are the same code:
//   - contact_force.hpp includes this file inside namespace hopperdem::one_lane, where
//     `Lanes` is one contact (V = double, M = bool): contact_force() and the models' scalar
//     entry points;
//   - pair_kernel.cpp includes it once per instruction set inside Highway's HWY_NAMESPACE, where
//     `Lanes` is a SIMD vector of contacts (V = hn::Vec, M = hn::Mask).
// It is text included inside a namespace (as Highway's own -inl headers are, per target): a
// template defined once outside a target's region could not call that target's vector code.
// So it has no include guard and includes nothing; its includer provides <cmath>, <cstdint>,
// <type_traits>, math/vec.hpp, normal_laws.hpp, the types of contact_force.hpp and `Lanes` with
//   using V, M;  set(x), zero(), sqrt(v), neg(v), pow(v, p), cbrt(v) (lane by lane, std::pow
//   and std::cbrt),
//   select(m, yes, no), when(m, v) (v where m, else 0), both(a, b), either(a, b), and_not(a, b)
//   (!a && b), negate(m), count(m) (lanes set), and + - * / < > <= on V.
// Every operation is one of IEEE arithmetic in a fixed order (no fused multiply-adds; max_of
// chooses as std::max on ties and NaN), so each lane's bits are the scalar contact's bits.
//
// Adding a model: its parameter struct beside the others (normal_laws.hpp, contact_force.hpp),
// its lane code here (a `response` overload for a normal law, a `tangential_force` overload for
// a tangential model, a `rolling_torque` overload for a rolling model, a `cohesive_response`
// overload for a cohesion model), its registry row
// (session/settings.cpp) and its analytic tests.

using V = Lanes::V;
using M = Lanes::M;

template <int D>
struct VVec {
  V c[D];
};
// The angular quantity: a vector in 3D, a scalar in 2D.
template <int D>
using VSpin = std::conditional_t<D == 3, VVec<3>, V>;

// std::max(a, b): b if a < b, else a (so a zero's sign and a NaN go as in std::max); std::min.
[[gnu::always_inline]] inline V max_of(V a, V b) { return Lanes::select(a < b, b, a); }
[[gnu::always_inline]] inline V min_of(V a, V b) { return Lanes::select(b < a, b, a); }

template <int D>
[[gnu::always_inline]] inline V dot(const VVec<D>& a, const VVec<D>& b) {
  V s = Lanes::zero();  // math/vec.hpp's dot starts from 0: 0 + (−0) is +0
  for (int k = 0; k < D; ++k) s = s + a.c[k] * b.c[k];
  return s;
}
template <int D>
[[gnu::always_inline]] inline VVec<D> scaled(const VVec<D>& a, V s) {
  VVec<D> r;
  for (int k = 0; k < D; ++k) r.c[k] = a.c[k] * s;
  return r;
}
template <int D>
[[gnu::always_inline]] inline VVec<D> plus(const VVec<D>& a, const VVec<D>& b) {
  VVec<D> r;
  for (int k = 0; k < D; ++k) r.c[k] = a.c[k] + b.c[k];
  return r;
}
template <int D>
[[gnu::always_inline]] inline VVec<D> minus(const VVec<D>& a, const VVec<D>& b) {
  VVec<D> r;
  for (int k = 0; k < D; ++k) r.c[k] = a.c[k] - b.c[k];
  return r;
}
template <int D>
[[gnu::always_inline]] inline VVec<D> zeros() {
  VVec<D> r;
  for (int k = 0; k < D; ++k) r.c[k] = Lanes::zero();
  return r;
}
template <int D>
[[gnu::always_inline]] inline VVec<D> select(M m, const VVec<D>& yes, const VVec<D>& no) {
  VVec<D> r;
  for (int k = 0; k < D; ++k) r.c[k] = Lanes::select(m, yes.c[k], no.c[k]);
  return r;
}
template <int D>
[[gnu::always_inline]] inline VVec<D> zero_unless(M m, const VVec<D>& a) {
  VVec<D> r;
  for (int k = 0; k < D; ++k) r.c[k] = Lanes::when(m, a.c[k]);
  return r;
}
// The 2D angular quantity (one lane) with the 3D one's operations.
[[gnu::always_inline]] inline V dot(V a, V b) { return a * b; }
[[gnu::always_inline]] inline V scaled(V a, V s) { return a * s; }
[[gnu::always_inline]] inline V minus(V a, V b) { return a - b; }
[[gnu::always_inline]] inline V select(M m, V yes, V no) { return Lanes::select(m, yes, no); }
template <int D>
[[gnu::always_inline]] inline VSpin<D> spin_zero() {
  if constexpr (D == 3) return zeros<3>();
  else return Lanes::zero();
}

// w × r (math/vec.hpp's cross for an angular quantity and a vector)
[[gnu::always_inline]] inline VVec<3> spin_cross(const VVec<3>& a, const VVec<3>& b) {
  return {{a.c[1] * b.c[2] - a.c[2] * b.c[1], a.c[2] * b.c[0] - a.c[0] * b.c[2], a.c[0] * b.c[1] - a.c[1] * b.c[0]}};
}
[[gnu::always_inline]]
inline VVec<2> spin_cross(V w, const VVec<2>& r) { return {{Lanes::neg(w) * r.c[1], w * r.c[0]}}; }
// a × b of two vectors, as an angular quantity
[[gnu::always_inline]] inline VVec<3> torque_cross(const VVec<3>& a, const VVec<3>& b) { return spin_cross(a, b); }
[[gnu::always_inline]]
inline V torque_cross(const VVec<2>& a, const VVec<2>& b) { return a.c[0] * b.c[1] - a.c[1] * b.c[0]; }

// --- the normal laws (SPEC §3.1, paper eqs 1–5): F_N and k_N = −dF_N/dr together ---
// Each takes r, its reciprocal (the normal was found with it), σ_ij and R*.
struct Response {
  V force, stiffness;
};
// Hooke (eq. 3): F_N = k (σ_ij − r), k_N = k.
[[gnu::always_inline]] inline Response response(const HookeLaw& law, V r, V, V sigma, V) {
  const V spring = Lanes::set(law.spring);
  return {spring * (sigma - r), spring};
}
// Hertz (eq. 1): F_N = (4/3) E* √(R* δ) δ, k_N = 2 E* √(R* δ) (eq. 4), δ = σ_ij − r.
[[gnu::always_inline]] inline Response response(const HertzLaw& law, V r, V, V sigma, V reduced_radius) {
  const V overlap = sigma - r;
  const V root = Lanes::sqrt(reduced_radius * overlap);
  return {Lanes::set(4.0 / 3.0 * law.modulus) * root * overlap, Lanes::set(2.0 * law.modulus) * root};
}
// Continuous interaction (eq. 2): F_N = (σ_ij/r)^{n+1}, k_N = (n+1) F_N / r (eq. 5); the power
// by repeated squaring where n + 1 is an integer up to 1024 (integer_power), else std::pow.
[[gnu::always_inline]] inline Response response(const ContinuousLaw& law, V, V inverse_r, V sigma, V) {
  V x = sigma * inverse_r, f = Lanes::set(1.0);
  const double power = law.exponent + 1.0;
  if (power == std::floor(power) && power <= 1024.0) {
    for (auto n = static_cast<unsigned>(power); n; n >>= 1u) {
      if (n & 1u) f = f * x;
      x = x * x;
    }
  } else {
    f = Lanes::pow(x, power);
  }
  return {f, Lanes::set(power) * f * inverse_r};
}

// What a pass's contacts count (ContactCounters), kept in lanes until the pass ends.
struct LaneCounters {
  std::uint64_t sliding = 0, damping_limited = 0;
  V largest_overlap, largest_normal, largest_tangential2;
};

// A dashpot coefficient: a fraction of critical damping 2c√(m k), c itself or c m, limited to
// m/Δt (the largest an explicit step integrates stably); a limited one is counted on `counted`.
struct Dashpot {
  DampingModel model;
  bool limit;
  double dt;
  [[gnu::always_inline]] V operator()(double fraction, V mass, V stiffness, M counted, std::uint64_t& limited) const {
    V gamma = model == DampingModel::critical_fraction ? Lanes::set(2.0 * fraction) * Lanes::sqrt(mass * stiffness)
              : model == DampingModel::absolute        ? Lanes::set(fraction)
                                                       : Lanes::set(fraction) * mass;
    if (limit) {
      const M over = gamma * Lanes::set(dt) > mass;
      gamma = Lanes::select(over, mass / Lanes::set(dt), gamma);
      limited += Lanes::count(Lanes::both(over, counted));
    }
    return gamma;
  }
};

// Rotates a stored δ_t onto the current tangent plane, keeping its magnitude (eq. 18).
template <int D>
[[gnu::always_inline]] inline VVec<D> rotate_onto_tangent_plane(const VVec<D>& displacement, const VVec<D>& normal) {
  const V stored = dot(displacement, displacement);
  const M nonzero = stored > Lanes::zero();
  const VVec<D> projected = minus(displacement, scaled(normal, dot(displacement, normal)));
  const V projected2 = dot(projected, projected);
  const M rescale = Lanes::both(nonzero, projected2 > Lanes::zero());
  const VVec<D> rescaled = scaled(projected, Lanes::sqrt(stored / projected2));
  return select(nonzero, select(rescale, rescaled, projected), displacement);
}

// The normal force the Coulomb cap and the rolling limit are taken against (a convention), and
// μ times it.
[[gnu::always_inline]] inline V capped_normal(V elastic, V total, CoulombCap cap) {
  return max_of(cap == CoulombCap::total ? total : elastic, Lanes::zero());
}
[[gnu::always_inline]] inline V coulomb_limit(const MaterialPair& material, V elastic, V total, CoulombCap cap) {
  return Lanes::set(material.friction) * capped_normal(elastic, total, cap);
}

// The tangential slot: what a model's `tangential_force` sees of the contact after the normal force.
template <int D>
struct TangentialLanes {
  VVec<D> normal, velocity;  // velocity: the tangential relative velocity v_t
  V elastic, total, overlap, normal_stiffness, mass;
  M counted;  // the lanes whose contacts are counted (ContactCounters)
};

// Both models' first step: δ_t rotated onto the tangent plane and advanced by v_t Δt.
template <int D>
[[gnu::always_inline]] inline VVec<D> advanced(const VVec<D>& displacement, const TangentialLanes<D>& c, double dt) {
  return plus(rotate_onto_tangent_plane(displacement, c.normal), scaled(c.velocity, Lanes::set(dt)));
}

// Mindlin-type friction with memory (SPEC §3.3, eqs 10–14, 17–18): δ_t updated in place, the
// tangential force on i returned.
template <int D>
[[gnu::always_inline]]
inline VVec<D> tangential_force(const MindlinTangential&, VVec<D>& displacement, const TangentialLanes<D>& c,
                                const MaterialPair& material, const ContactConventions& conventions,
                                const Dashpot& dashpot, LaneCounters& counters) {
  const V zero = Lanes::zero(), one = Lanes::set(1.0);
  displacement = advanced(displacement, c, dashpot.dt);
  // gross sliding at δ_max = δ_R δ_n (eq. 13); no limit: no displacement held
  const V limit = Lanes::set(material.displacement_ratio) * c.overlap;
  const M no_limit = limit <= zero;
  displacement = select(no_limit, zeros<D>(), displacement);
  if (material.friction <= 0.0) return zeros<D>();
  const M live = Lanes::and_not(no_limit, c.counted);  // the contacts that go on, counted
  // The divisions are independent of one another so that they overlap (the kernel is bound by
  // the latency of its divisions and square roots).
  const V inverse_limit = one / limit;
  const V magnitude2 = dot(displacement, displacement);
  const V magnitude = Lanes::sqrt(magnitude2);
  const V inverse_magnitude = Lanes::when(magnitude2 > zero, one / magnitude);
  const M sliding = magnitude2 > limit * limit;
  displacement = select(sliding, scaled(displacement, limit * inverse_magnitude), displacement);
  const V used = Lanes::select(sliding, limit, magnitude);
  const V inverse_used = Lanes::select(sliding, inverse_limit, inverse_magnitude);
  counters.sliding += Lanes::count(Lanes::both(sliding, live));
  // F_T = −μ F_N [1 − (1 − |δ_t|/δ_max)^{3/2}] δ_t/|δ_t| (eq. 10). Clamped: at gross sliding
  // used = limit, and a fused multiply-add (-march=native, aarch64) makes 1 − limit·(1/limit) a
  // rounding below zero, whose square root is NaN.
  const V remaining = max_of(one - used * inverse_limit, zero);
  const V root = Lanes::sqrt(remaining);
  const V coefficient = Lanes::set(-material.friction) * c.elastic * (one - remaining * root) * inverse_used;
  VVec<D> force = scaled(displacement, coefficient);
  // damping (eq. 11) with the Mindlin slope: initially k_T0 = 3 μ F_N / (2 δ_max)
  const V initial_stiffness = Lanes::set(1.5 * material.friction) * c.elastic * inverse_limit;
  const V stiffness =
      conventions.tangential_slope == DampingSlope::initial ? initial_stiffness : initial_stiffness * root;
  force = minus(force, scaled(c.velocity, dashpot(material.tangential_damping, c.mass, stiffness, live,
                                                  counters.damping_limited)));
  // Coulomb cap (convention: on the total tangential force, against μ F_n)
  const V cap = coulomb_limit(material, c.elastic, c.total, conventions.coulomb_cap);
  const V force2 = dot(force, force);
  force = select(force2 > cap * cap, scaled(force, cap / Lanes::sqrt(force2)), force);
  return zero_unless(Lanes::negate(no_limit), force);
}

// The linear tangential spring with a Coulomb cap (Cundall & Strack 1979; LAMMPS
// gran/hooke/history, LIGGGHTS tangential history): F_t = −k_t δ_t − γ_t v_t, δ_t carried and
// rotated as in the Mindlin model. Where |F_t| would exceed μ F_n it is capped, and δ_t is reset
// to the displacement that gives the capped force with the same dashpot term, so the spring
// holds exactly μ F_n while sliding (as pair_gran_hooke_history does). Not SPEC's model: an
// option (contact.tangential = "linear") for cross-code comparison.
template <int D>
[[gnu::always_inline]]
inline VVec<D> tangential_force(const LinearTangential&, VVec<D>& displacement, const TangentialLanes<D>& c,
                                const MaterialPair& material, const ContactConventions& conventions,
                                const Dashpot& dashpot, LaneCounters& counters) {
  const V zero = Lanes::zero();
  displacement = advanced(displacement, c, dashpot.dt);
  // k_t: the setting, or 2/7 of k_N (linear_tangential_stiffness)
  const V stiffness = material.tangential_stiffness > 0.0 ? Lanes::set(material.tangential_stiffness)
                                                          : Lanes::set(2.0 / 7.0) * c.normal_stiffness;
  const M no_spring = stiffness <= zero;  // no spring to hold a displacement
  const M live = Lanes::and_not(no_spring, c.counted);
  const V gamma = dashpot(material.tangential_damping, c.mass, stiffness, live, counters.damping_limited);
  VVec<D> force = minus(scaled(displacement, Lanes::neg(stiffness)), scaled(c.velocity, gamma));
  const V cap = coulomb_limit(material, c.elastic, c.total, conventions.coulomb_cap);
  const V force2 = dot(force, force);
  const M sliding = force2 > cap * cap;
  const V scale = cap / Lanes::sqrt(force2);
  // −k_t δ' − γ v = scale (−k_t δ − γ v)  ⇔  δ' = scale (δ + γ v/k_t) − γ v/k_t
  const VVec<D> dashpot_displacement = scaled(c.velocity, gamma / stiffness);
  displacement = select(sliding, minus(scaled(plus(displacement, dashpot_displacement), scale), dashpot_displacement),
                        displacement);
  force = select(sliding, scaled(force, scale), force);
  counters.sliding += Lanes::count(Lanes::both(sliding, live));
  displacement = select(no_spring, zeros<D>(), displacement);
  return select(no_spring, zeros<D>(), force);
}

// The rolling slot: what a model's `rolling_torque` sees of the contact after the normal force.
template <int D>
struct RollingLanes {
  VVec<D> normal;
  VSpin<D> rolling;  // ω_r: ω_i − ω_j (a wall: ω_i) less its twist about n
  V radius, inertia, elastic, total, normal_stiffness;  // R_r, q (RollingInertia), F_N, F_n, k_N
  M counted;
};
// The relative spin less its twist about the normal (a disc's spin is all rolling).
[[gnu::always_inline]] inline VVec<3> rolling_part(const VVec<3>& spin, const VVec<3>& normal) {
  return minus(spin, scaled(normal, dot(spin, normal)));
}
[[gnu::always_inline]] inline V rolling_part(V spin, const VVec<2>&) { return spin; }
// A stored rolling torque turned with the contact (3D; a disc's has no direction to turn).
[[gnu::always_inline]] inline V rotate_onto_tangent_plane(V torque, const VVec<2>&) { return torque; }
// μ_r R_r F_n: the largest rolling torque.
template <int D>
[[gnu::always_inline]] inline V rolling_limit(const RollingLanes<D>& c, const MaterialPair& material,
                                              CoulombCap cap) {
  return Lanes::set(material.rolling_friction) * c.radius * capped_normal(c.elastic, c.total, cap);
}

// Model A (Ai et al. 2011; Zhou et al. 1999): M_r = −μ_r R_r F_n ω_r/|ω_r|, its magnitude at
// most I* |ω_r|/Δt, the torque that stops the relative rolling in one step: near rest the
// torque would otherwise flip sign every step and drive a spin the other way. It is always
// against ω_r, so it only takes energy. Returns M_r on i; it keeps no history.
template <int D>
[[gnu::always_inline]]
inline VSpin<D> rolling_torque(const ConstantRolling&, VSpin<D>&, const RollingLanes<D>& c, const MaterialPair& material,
                               const ContactConventions& conventions, double dt, LaneCounters&) {
  const V speed2 = dot(c.rolling, c.rolling);
  const V inverse_speed = Lanes::when(speed2 > Lanes::zero(), Lanes::set(1.0) / Lanes::sqrt(speed2));
  const V coefficient = min_of(rolling_limit(c, material, conventions.coulomb_cap) * inverse_speed,
                               Lanes::set(RollingInertia<D>::kCentre / dt) * c.inertia);
  return scaled(c.rolling, Lanes::neg(coefficient));
}

// Model C, the elastic–plastic spring–dashpot (Ai et al. 2011; LIGGGHTS epsd): the spring's
// torque M_k, kept per contact and turned with it, grows by −k_r ω_r Δt and is capped at
// μ_r R_r F_n (full mobilisation: it then rolls at that torque, and the dashpot is off, Ai's
// f = 0); below the cap the dashpot adds −C_r ω_r, C_r = 2 η_r √(I_r k_r), limited to I_r/Δt
// as the other dashpots are. `spring` is M_k, updated in place; returns M_r on i.
template <int D>
[[gnu::always_inline]]
inline VSpin<D> rolling_torque(const EpsdRolling&, VSpin<D>& spring, const RollingLanes<D>& c,
                               const MaterialPair& material, const ContactConventions& conventions, double dt,
                               LaneCounters& counters) {
  const V zero = Lanes::zero();
  const V limit = rolling_limit(c, material, conventions.coulomb_cap);
  const V stiffness = material.rolling_stiffness > 0.0
                          ? Lanes::set(material.rolling_stiffness)
                          : Lanes::set(epsd_stiffness_factor(material)) * c.radius * c.radius * c.normal_stiffness;
  const M no_spring = Lanes::either(limit <= zero, stiffness <= zero);
  spring = minus(rotate_onto_tangent_plane(spring, c.normal), scaled(c.rolling, stiffness * Lanes::set(dt)));
  const V magnitude2 = dot(spring, spring);
  const M mobilised = magnitude2 > limit * limit;
  spring = select(mobilised, scaled(spring, limit / Lanes::sqrt(magnitude2)), spring);
  spring = select(no_spring, spin_zero<D>(), spring);
  const V inertia = Lanes::set(RollingInertia<D>::kContact) * c.inertia;
  V damping = Lanes::set(2.0 * material.rolling_damping) * Lanes::sqrt(inertia * stiffness);
  const M damped = Lanes::and_not(Lanes::either(mobilised, no_spring), c.counted);
  if (conventions.limit_damping) {
    const M over = damping * Lanes::set(dt) > inertia;
    damping = Lanes::select(over, inertia / Lanes::set(dt), damping);
    counters.damping_limited += Lanes::count(Lanes::both(over, damped));
  }
  const VSpin<D> dashpot = select(Lanes::either(mobilised, no_spring), spin_zero<D>(), scaled(c.rolling, damping));
  return minus(spring, dashpot);
}

// A contact as the pass has found it (ContactGeometry), and what it gives (ContactResult).
template <int D>
struct GeometryLanes {
  VVec<D> normal, relative_velocity;  // n from i to j; i's velocity relative to j's at the contact
  V separation, inverse_separation, sigma, reduced_radius, cutoff, mass;
  // for the rolling slot only: ω_i − ω_j (a wall: ω_i), R_r and q (ContactGeometry)
  VSpin<D> spin;
  V rolling_radius, rolling_inertia;
  // the lanes that hold a contact this pass counts: one in the list's range that touches (or,
  // with a cohesion model, is bonded), and of a pair straddling two ranks only on the rank of
  // its lower id's particle
  M counted;
};
template <int D>
struct ForceLanes {
  VVec<D> force_on_i, tangential;  // −F_n n + F_t, and F_t (for the torques)
  V elastic_normal, total_normal, normal_stiffness;
  VSpin<D> rolling_torque;  // M_r on i (NoRolling: not set)
};

// The cohesion slot: a bonded contact's normal stage, in place of the law's response alone.
struct CohesiveResponse {
  V elastic, stiffness;  // the solid contact's compressive force and stiffness (0 where none)
  V attraction;          // ≥ 0, taken off the normal force
  V overlap;             // the δ_n the tangential slot sees
  M contact;             // the surfaces touch: damping, friction and rolling resistance act
  M held;                // the bond holds: the contact goes on (its bond stays 1)
};

// JKR with the Hertz law (JkrCohesion): a from δ = a²/R − c√a (c = √(2πΓ/E*)), i.e. x = √a the
// largest root of x⁴ − Rc x − Rδ = 0, by Ferrari's resolvent m³ + Rδ m − R²c²/8 = 0, whose one
// real root (δ above the break) is Cardano's, written m = 2h/(t² + P/3 + (P/3t)²), t = ∛(h + √Δ),
// h = R²c²/16, P = Rδ, Δ = h² + P³/27: free of the cancellation of t − P/(3t) under compression.
// Then x = (√(2m) + √(2Rc/√(2m) − 2m))/2. Δ ≤ 0 is the break (the two roots meet at δ_c).
template <int D>
[[gnu::always_inline]] inline CohesiveResponse cohesive_response(const JkrCohesion&, const HertzLaw& law,
                                                                 const GeometryLanes<D>& g, V bond,
                                                                 const MaterialPair& material) {
  const V zero = Lanes::zero();
  const V radius = g.reduced_radius, overlap = g.sigma - g.separation;
  const M touching = overlap > zero;
  if (material.surface_energy <= 0.0) {  // no adhesion (a wall's Γ = 0): the Hertz law
    const Response hertz = response(law, g.separation, g.inverse_separation, g.sigma, radius);
    return {Lanes::when(touching, hertz.force), Lanes::when(touching, hertz.stiffness), zero, overlap, touching,
            touching};
  }
  const double c = std::sqrt(2.0 * cohesion::kPi * material.surface_energy / law.modulus);
  const V p = radius * overlap;
  const V h = radius * radius * Lanes::set(c * c / 16.0);
  const V discriminant = h * h + p * p * p * Lanes::set(1.0 / 27.0);
  const M held = Lanes::either(touching, Lanes::both(bond > zero, discriminant > zero));
  const V t = Lanes::cbrt(h + Lanes::sqrt(max_of(discriminant, zero)));
  const V s = p / (Lanes::set(3.0) * t);
  const V m = (h + h) / (t * t + p * Lanes::set(1.0 / 3.0) + s * s);
  const V w = Lanes::sqrt(m + m);
  const V x = Lanes::set(0.5) * (w + Lanes::sqrt(max_of(Lanes::set(2.0 * c) * radius / w - (m + m), zero)));
  const V a = x * x;
  const V elastic = Lanes::set(4.0 / 3.0 * law.modulus) * a * a * a / radius;  // 4E*a³/(3R)
  const V attraction =
      Lanes::set(std::sqrt(8.0 * cohesion::kPi * material.surface_energy * law.modulus)) * a * x;  // √(8πΓE*a³)
  return {Lanes::when(held, elastic), Lanes::when(held, Lanes::set(2.0 * law.modulus) * a), Lanes::when(held, attraction),
          a * a / radius,  // the Hertz overlap of contact radius a, for δ_max
          held, held};
}

// The liquid bridge (LiquidBridge) beside any normal law: the law's force where the surfaces
// touch (r below the cut-off), the bridge's F = 2πRγ cos θ/(1 + 1.05Ŝ + 2.5Ŝ²) while it holds.
template <int D, class Law>
[[gnu::always_inline]] inline CohesiveResponse cohesive_response(const LiquidBridge&, const Law& law,
                                                                 const GeometryLanes<D>& g, V bond,
                                                                 const MaterialPair& material) {
  const V zero = Lanes::zero();
  const Response normal = response(law, g.separation, g.inverse_separation, g.sigma, g.reduced_radius);
  const M touching = g.separation < g.cutoff;
  const V elastic = Lanes::when(touching, normal.force), stiffness = Lanes::when(touching, normal.stiffness);
  const V overlap = g.cutoff - g.separation;
  if (material.bridge_volume <= 0.0 || material.surface_tension <= 0.0)  // no liquid (a dry wall)
    return {elastic, stiffness, zero, overlap, touching, touching};
  const V gap = g.separation - g.cutoff;
  const M held = Lanes::either(touching, Lanes::both(bond > zero, gap < Lanes::set(cohesion::bridge_rupture_gap(material))));
  const V radius = g.reduced_radius + g.reduced_radius;  // R = 2R*
  const V s = max_of(gap, zero) * Lanes::sqrt(radius * Lanes::set(1.0 / material.bridge_volume));
  const V at_touch = Lanes::set(cohesion::bridge_force_at_touch(material, 0.5)) * radius;  // 2πγ cos θ · R
  const V attraction = at_touch / (Lanes::set(1.0) + s * (Lanes::set(1.05) + Lanes::set(2.5) * s));
  return {elastic, stiffness, Lanes::when(held, attraction), overlap, touching, held};
}

// The whole contact (SPEC §3.1–3.4, and a rolling torque and a cohesive attraction beside it);
// `displacement` is its stored δ_t, `rolling_history` its rolling model's (EpsdRolling: M_k) and
// `bond` its cohesion model's (1 bonded, else 0), updated in place.
template <int D, class Law, class Tangential, class Rolling, class Cohesion>
[[gnu::always_inline]]
inline ForceLanes<D> contact_lanes(const Law& law, const Tangential& tangential, const Rolling& rolling,
                                   const Cohesion& cohesion, const GeometryLanes<D>& g, VVec<D>& displacement,
                                   VSpin<D>& rolling_history, V& bond, const MaterialPair& material,
                                   const ContactConventions& conventions, const Dashpot& dashpot,
                                   LaneCounters& counters) {
  Response normal;
  V overlap;  // δ_n measured from the cut-off
  M counted = g.counted;
  [[maybe_unused]] CohesiveResponse bonded;
  if constexpr (Cohesion::kBond) {
    bonded = cohesive_response<D>(cohesion, law, g, bond, material);
    normal = {bonded.elastic, bonded.stiffness};
    overlap = bonded.overlap;
    counted = Lanes::both(counted, bonded.contact);
  } else {
    normal = response(law, g.separation, g.inverse_separation, g.sigma, g.reduced_radius);
    overlap = g.cutoff - g.separation;
  }
  const V approach_speed = dot(g.relative_velocity, g.normal);  // v_n > 0 approaching
  const V damping = dashpot(material.normal_damping, g.mass, normal.stiffness, counted, counters.damping_limited);
  V total = normal.force + damping * approach_speed;  // eq. 9
  if constexpr (Cohesion::kBond) total = Lanes::when(bonded.contact, total);  // no dashpot without a contact
  if (conventions.no_attraction) total = max_of(total, Lanes::zero());
  const VVec<D> tangential_velocity = minus(g.relative_velocity, scaled(g.normal, approach_speed));
  const TangentialLanes<D> slot{g.normal, tangential_velocity, normal.force, total, overlap, normal.stiffness, g.mass,
                                counted};
  VVec<D> tangential_force_i = tangential_force(tangential, displacement, slot, material, conventions, dashpot, counters);
  if constexpr (Cohesion::kBond) {  // a bridge across a gap holds no friction
    tangential_force_i = zero_unless(bonded.contact, tangential_force_i);
    displacement = zero_unless(bonded.contact, displacement);
  }
  counters.largest_overlap = max_of(counters.largest_overlap, Lanes::when(g.counted, g.sigma - g.separation));
  counters.largest_normal = max_of(counters.largest_normal, Lanes::when(g.counted, normal.force));
  // squared here, rooted once per pass (no extra square root per contact)
  counters.largest_tangential2 =
      max_of(counters.largest_tangential2, Lanes::when(g.counted, dot(tangential_force_i, tangential_force_i)));
  V net = total;
  if constexpr (Cohesion::kBond) {
    net = total - bonded.attraction;
    bond = Lanes::when(bonded.held, Lanes::set(1.0));
  }
  ForceLanes<D> out{minus(tangential_force_i, scaled(g.normal, net)), tangential_force_i, normal.force, net,
                    normal.stiffness, {}};
  if constexpr (Rolling::kTorque) {
    const RollingLanes<D> slot_r{g.normal,      rolling_part(g.spin, g.normal), g.rolling_radius, g.rolling_inertia,
                                 normal.force,  total,                          normal.stiffness, counted};
    out.rolling_torque = rolling_torque(rolling, rolling_history, slot_r, material, conventions, dashpot.dt, counters);
  }
  return out;
}
