// The engine's walls: a mesh's sliding gate, the walls with a prescribed motion, the
// particle–wall pass and each particle's candidate patches.
#include "hopperdem/sim/engine.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <variant>

#include "hopperdem/errors.hpp"

namespace hopperdem {

template <int D>
void Engine<D>::slide_gate(const Vec<D>& velocity) {
  Bounds<D> gate{};
  bool first = true;
  for (const auto& patch : container_.patches)
    if (patch.is_gate) {
      if (first) gate = patch.bounds(), first = false;
      gate.include(patch.bounds());
    }
  const double speed = norm(velocity);
  if (first || speed <= 0.0) return;
  double width = 0.0;  // the gate's extent along the way it slides
  for (int k = 0; k < D; ++k) width += std::abs(velocity[k] / speed) * (gate.upper[k] - gate.lower[k]);
  gate_velocity_ = velocity;
  gate_travel_left_ = width;
  give_gate_velocity();
}

template <int D>
void Engine<D>::give_gate_velocity() {
  for (auto& patch : container_.patches)
    if (patch.is_gate) patch.velocity = gate_velocity_;
}

template <int D>
void Engine<D>::place_gate() {
  if constexpr (D == 3)
    for (std::size_t w = 0; w < container_.patches.size(); ++w)
      if (container_.patches[w].is_gate) {
        Triangle moved = std::get<Triangle>(wall_start_[w]);  // a mesh's (session/scenario checks)
        moved.translate(gate_moved_);
        container_.patches[w].shape = moved;
      }
  patch_grid_stale_ = true;
}

template <int D>
void Engine<D>::move_gate(double dt) {
  const Vec<D> step = dt * gate_velocity_;
  gate_moved_ += step;
  place_gate();
  gate_travel_left_ -= norm(step);
  wall_travel_since_rebuild_ += norm(step);
  if (gate_travel_left_ <= 0.0) {  // out of the way: gone
    gate_travel_left_ = 0.0;
    gate_velocity_ = {};
    for (auto& patch : container_.patches)
      if (patch.is_gate) patch.active = false, patch.velocity = {};
  }
}

namespace {

// A patch's corners (the farthest of its points from any line is one of them).
std::vector<Vec2> corners(const Segment& s) { return {s.a, s.b}; }
std::vector<Vec3> corners(const Triangle& t) { return {t.a, t.b, t.c}; }
std::vector<Vec3> corners(const Rectangle& r) {
  const Vec3 su = r.half_u * r.u, sv = r.half_v * r.v;
  return {r.center - su - sv, r.center - su + sv, r.center + su - sv, r.center + su + sv};
}
std::vector<Vec3> corners(const RevolvedSegment&) { return {}; }  // never moves

}  // namespace

template <int D>
void Engine<D>::set_up_moving_walls() {
  auto& patches = container_.patches;
  patch_motion_ = patch_motions(patches, settings_.wall_motions);
  motions_.clear();
  for (const NamedMotion& named : settings_.wall_motions) motions_.push_back(named.motion);
  if (std::all_of(patch_motion_.begin(), patch_motion_.end(), [](int m) { return m < 0; })) motions_.clear();
  if (motions_.empty() && container_.gate() < 0) return;
  if (wall_start_.empty())  // once: the walls as built
    for (const auto& patch : patches) {
      wall_start_.push_back(patch.shape);
      normal_start_.push_back(patch.plane_normal);
    }
  motion_reach_.assign(motions_.size(), 0.0);
  for (std::size_t w = 0; w < patches.size(); ++w)
    if (const int m = patch_motion_[w]; m >= 0) {
      const WallMotion& motion = motions_[m];
      const Vec<D> centre = WallMotion::lead<D>(motion.centre);
      for (const Vec<D>& x : std::visit([](const auto& s) { return corners(s); }, wall_start_[w])) {
        double distance;  // from the axis
        if constexpr (D == 3) distance = norm(cross(motion.axis, x - centre));
        else distance = norm(x - centre);
        motion_reach_[m] = std::max(motion_reach_[m], distance);
      }
    }
  place_moving_walls(time_);
}

template <int D>
void Engine<D>::set_wall_motions(std::vector<NamedMotion> motions) {
  const std::vector<NamedMotion> before = std::exchange(settings_.wall_motions, std::move(motions));
  try {
    set_up_moving_walls();
  } catch (...) {  // a motion refused: the walls keep theirs
    settings_.wall_motions = before;
    set_up_moving_walls();
    throw;
  }
  wall_travel_since_rebuild_ = std::numeric_limits<double>::infinity();  // a rebuild, whatever moved where
}

template <int D>
void Engine<D>::translate_wall(const std::string& name, const Vec<D>& velocity) {
  std::vector<NamedMotion> motions = settings_.wall_motions;
  auto named = std::find_if(motions.begin(), motions.end(), [&](const NamedMotion& m) { return m.wall == name; });
  WallMotion translation;
  translation.kind = MotionKind::translation;
  translation.start = time_;
  for (int k = 0; k < D; ++k) translation.velocity[k] = velocity[k];
  if (named != motions.end()) {
    if (named->motion.kind == MotionKind::rotation || named->motion.kind == MotionKind::vibration)
      throw InputError(fmt::format("the wall '{}' has a {} from its settings: only a translating or a still wall is "
                                   "moved at a velocity",
                                   name, kMotionKindNames[static_cast<int>(named->motion.kind)]));
    translation.offset = named->motion.shift(time_);
    named->motion = translation;
  } else {
    motions.push_back({name, translation});
  }
  set_wall_motions(std::move(motions));
}

template <int D>
void Engine<D>::place_moving_walls(double t) {
  std::vector<WallMotion::Pose<D>> poses;
  for (const WallMotion& motion : motions_) poses.push_back(motion.pose<D>(t));
  for (std::size_t w = 0; w < container_.patches.size(); ++w) {
    const int m = patch_motion_[w];
    if (m < 0) continue;
    const WallMotion& motion = motions_[m];
    WallPatch<D>& patch = container_.patches[w];
    patch.shape = std::visit(
        [&](const auto& start) -> WallShape<D> {
          if constexpr (std::is_same_v<std::decay_t<decltype(start)>, RevolvedSegment>) return start;  // refused above
          else return placed(start, poses[m]);
        },
        wall_start_[w]);
    patch.plane_normal = poses[m].orient(normal_start_[w]);
    patch.velocity = WallMotion::lead<D>(motion.shift_velocity(t));
    patch.spin = motion.spin_vector<D>(t);
    patch.centre = WallMotion::lead<D>(motion.centre);
  }
  patch_grid_stale_ = true;
}

template <int D>
Container<D> Engine<D>::container_as_built() const {
  Container<D> built = container_;
  for (std::size_t w = 0; w < wall_start_.size(); ++w) {
    WallPatch<D>& patch = built.patches[w];
    patch.shape = wall_start_[w];
    patch.plane_normal = normal_start_[w];
  }
  return built;
}

template <int D>
void Engine<D>::move_walls() {
  const double before = time_, after = static_cast<double>(step_count_ + 1) * settings_.step;  // as step() sets time_
  double travel = 0.0;
  for (std::size_t m = 0; m < motions_.size(); ++m)
    travel = std::max(travel, motions_[m].travel(before, after, motion_reach_[m]));
  wall_travel_since_rebuild_ += travel;
  place_moving_walls(after);
}

// The wall pass, dispatched on the rolling and cohesion models once, not per contact: they
// decide which histories a contact keeps. The contacts themselves are computed a batch at a
// time, each batch dispatched on all four slots.
template <int D>
void Engine<D>::wall_pass() {
  std::visit([&]<class Rolling, class Cohesion>(const Rolling&, const Cohesion&) { wall_forces<Rolling, Cohesion>(); },
             settings_.rolling, settings_.cohesion);
}

// Particle–wall contacts: the mirror-image particle of SPEC §4, one history per
// (particle, patch), one contact where two patches of a surface meet at the same point,
// and the history handed on when the nearest point moves to the neighbouring patch. Each
// particle's contacts and histories are its own, so particles are independent.
template <int D>
template <class Rolling, class Cohesion>
void Engine<D>::wall_forces() {
  struct Candidate {
    int patch;
    Vec<D> point;
    double distance2;
  };
  Particles<D>& p = particles_;
  const auto& patches = container_.patches;
  const std::size_t materials = wall_materials_.size();
  const ContactConventions& conventions = settings_.conventions;
  const bool mirror = conventions.wall == WallModel::mirror;
  const double dt = settings_.step;
  std::atomic<bool> overfull{false};  // any thread's particle
  // The contacts are found particle by particle, computed a batch at a time (by the vector
  // kernel, or by contact_force one by one where it lacks the law or is switched off), then
  // added to their particles in order.
  const bool vector = settings_.vector_pass;
  if (wall_candidates_revision_ != neighbors_.revision()) find_wall_candidates();
  const bool listed = patches.size() > 64;  // candidates in lists, else in a bit mask
  const bool meshed = container_.kind == ContainerKind::mesh;

  in_parallel(threads_, [&] {
    const int t = thread_index();
    ContactCounters counters;  // on this thread's stack (no false sharing), merged below
    auto& records = thread_records_[t];
    std::array<Candidate, WallHistory<D>::kCapacity + 1> candidates;
    std::vector<Candidate> in_reach;  // a particle's patches within its reach, before merging
    // The batch's contacts: whose, which of its wall histories, where, and the lever arm.
    struct Owner {
      std::uint32_t particle;
      int slot, patch;
      Vec<D> point;
      double lever;
    };
    ContactBatch<D>* batches = &wall_batches_[t * materials];
    std::vector<std::array<Owner, ContactBatch<D>::kCapacity>> owners_of(materials);
    for (std::size_t m = 0; m < materials; ++m) {
      batches[m].count = 0;
      batches[m].rolling = Rolling::kTorque;
    }
    auto flush = [&](std::size_t m) {
      ContactBatch<D>& batch = batches[m];
      const auto& owners = owners_of[m];
      const MaterialPair& material = wall_materials_[m];
      const EngineSettings& s = settings_;
      if (vector)
        vector_contact_batch(batch, s.law, s.tangential, s.rolling, s.cohesion, material, conventions, dt, counters);
      else
        scalar_contact_batch(batch, s.law, s.tangential, s.rolling, s.cohesion, material, conventions, dt, counters);
      for (std::size_t m = 0; m < batch.count; ++m) {
        const Owner& owner = owners[m];
        const std::size_t i = owner.particle;
        if constexpr (Cohesion::kBond) {
          if (!(batch.bond[m] > 0.0)) {  // within a bond's reach but not bonded (or its bond broke): none
            p.wall_history[i].patch[owner.slot] = -1;
            continue;
          }
          p.wall_history[i].bond[owner.slot] = batch.bond[m];
        }
        const Vec<D> normal = batch.get(batch.normal, m), force = batch.get(batch.force_on_i, m),
                     tangential_force = batch.get(batch.tangential, m), displacement = batch.get(batch.displacement, m);
        p.force[i] += force;
        if constexpr (Rolling::kTorque) {  // T = a n × F_t + M_r
          p.torque[i] += cross(owner.lever * normal, tangential_force) + batch.get_spin(batch.rolling_torque, m);
          if constexpr (Rolling::kHistory)
            p.wall_history[i].rolling[owner.slot] = batch.get_spin(batch.rolling_history, m);
        } else {
          p.torque[i] += cross(owner.lever * normal, tangential_force);
        }
        p.wall_history[i].displacement[owner.slot] = displacement;
        if (recording_ != Recording::none)
          records.push_back({true, p.id[i], static_cast<std::uint64_t>(owner.patch), owner.point, normal, force,
                             batch.elastic_normal[m], tangential_force, displacement,
                             std::visit(
                                 [&](const auto& tangential) {
                                   return tangential.displacement_limit(material, batch.cutoff[m] - batch.separation[m],
                                                                        batch.total_normal[m], batch.normal_stiffness[m]);
                                 },
                                 settings_.tangential)});
      }
      batch.count = 0;
    };
    // Only this rank's particles near a wall (a ghost's wall contacts are its owner's; the
    // others have no wall history: find_wall_candidates ended it).
#pragma omp for schedule(static)
    for (std::size_t q = 0; q < near_wall_.size(); ++q) {
      const std::size_t i = near_wall_[q];
      const double reach = 0.5 * cutoff_ratio_ * p.diameter[i] + wall_bond_reach_;  // 2h < σ_c (and a bond's)
      int found = 0;
      // One contact per point of a surface: two patches of a surface with the same nearest
      // point (their shared edge or corner) are one contact, and so are two triangles of one
      // smooth region whose planes differ by less than the feature angle (a sphere over a
      // flat triangulation, in a shallow fold, or over a seam of a faceted cylinder): the
      // nearer one stands. Triangles of a region facing other ways (across a narrow tube) are
      // other contacts.
      const Vec<D>& x = p.position[i];
      auto within_reach = [&](std::size_t w, auto&& use) {
        if (!patches[w].active) return;
        const Vec<D> point = patches[w].nearest(x);
        if (const double distance2 = norm2(point - x); distance2 < reach * reach)
          use(Candidate{static_cast<int>(w), point, distance2});
      };
      // The patches it may touch, in order (most particles: none).
      auto each_patch = [&](auto&& use) {
        if (listed)
          for (std::uint32_t k = candidate_start_[q]; k < candidate_start_[q + 1]; ++k) use(candidate_patches_[k]);
        else
          for (std::uint64_t near = wall_candidates_[i]; near; near &= near - 1)
            use(static_cast<std::size_t>(std::countr_zero(near)));
      };
      // A triangle whose nearest point is on its edge or corner, and on a nearer triangle of
      // its surface, is no contact: the surface comes closer beside it (all the facets near a
      // cone's apex, the face beyond a convex edge).
      auto shadowed = [&](const Candidate& c) {
        const WallPatch<D>& patch = patches[c.patch];
        if (patch.smooth_region < 0) return false;  // an analytic patch
        if constexpr (D == 3)
          if (norm2(cross(x - c.point, patch.plane_normal)) < 1e-18 * c.distance2) return false;  // inside the face
        return std::any_of(in_reach.begin(), in_reach.end(), [&](const Candidate& nearer) {
          const WallPatch<D>& other = patches[nearer.patch];
          return nearer.distance2 < c.distance2 && other.surface == patch.surface &&
                 std::abs(dot(c.point - nearer.point, other.plane_normal)) < 1e-9 &&  // in its plane, first
                 norm2(other.nearest(c.point) - c.point) < 1e-18;
        });
      };
      auto consider = [&](const Candidate& candidate) {
        const auto w = static_cast<std::size_t>(candidate.patch);
        const Vec<D>& point = candidate.point;
        const double distance2 = candidate.distance2;
        const int region = patches[w].smooth_region;
        for (int c = 0; c < found; ++c) {
          const WallPatch<D>& earlier = patches[candidates[c].patch];
          if (earlier.surface != patches[w].surface) continue;
          const bool same = norm2(candidates[c].point - point) < 1e-20 ||
                            (region >= 0 && earlier.smooth_region == region &&
                             std::abs(dot(earlier.plane_normal, patches[w].plane_normal)) > container_.feature_cosine);
          if (!same) continue;
          if (distance2 < candidates[c].distance2) candidates[c] = {static_cast<int>(w), point, distance2};
          return;
        }
        candidates[found++] = {static_cast<int>(w), point, distance2};
      };
      if (meshed) {  // all within reach first: a triangle may be shadowed by one listed after it
        in_reach.clear();
        each_patch([&](std::size_t w) { within_reach(w, [&](const Candidate& c) { in_reach.push_back(c); }); });
        for (const Candidate& c : in_reach)
          if (found <= WallHistory<D>::kCapacity && !shadowed(c)) consider(c);
      } else {
        each_patch([&](std::size_t w) {
          if (found <= WallHistory<D>::kCapacity) within_reach(w, consider);
        });
      }
      if (found > WallHistory<D>::kCapacity) {
        overfull.store(true, std::memory_order_relaxed);
        found = WallHistory<D>::kCapacity;
      }
      WallHistory<D>& old = p.wall_history[i];
      if (found == 0) {  // most particles: nothing to compute, and no history to rewrite unless one ended
        if (!old.empty()) old = {};
        continue;
      }
      WallHistory<D> fresh;
      auto touching = [&](int patch) {
        return std::any_of(candidates.begin(), candidates.begin() + found,
                           [&](const Candidate& c) { return c.patch == patch; });
      };
      for (int c = 0; c < found; ++c) {
        const Candidate& contact = candidates[c];
        // Its own history, else that of a patch of the same surface it has just left.
        int slot = -1;
        for (int s = 0; s < WallHistory<D>::kCapacity && slot < 0; ++s)
          if (old.patch[s] == contact.patch) slot = s;
        for (int s = 0; s < WallHistory<D>::kCapacity && slot < 0; ++s)
          if (old.patch[s] >= 0 && patches[old.patch[s]].surface == patches[contact.patch].surface &&
              !touching(old.patch[s]))
            slot = s;
        Vec<D> displacement = slot >= 0 ? old.displacement[slot] : Vec<D>{};
        Spin<D> spring = slot >= 0 ? old.rolling[slot] : Spin<D>{};
        const double bond = slot >= 0 ? old.bond[slot] : 0.0;
        if (slot >= 0) old.patch[slot] = -1;  // handed on once

        const double h = std::sqrt(contact.distance2);
        const double inverse_h = 1.0 / h;
        const Vec<D> normal = (contact.point - p.position[i]) * inverse_h;
        const double radius = 0.5 * p.diameter[i];
        // Mirror image (SPEC §4): r = 2h, σ_ij = d_i, R* = R_i/2. Plane: r = h, σ_ij = R* = R_i.
        const double separation = mirror ? 2.0 * h : h;
        const PairShape shape = mirror ? PairShape{p.diameter[i], 0.5 * radius} : PairShape{radius, radius};
        const double lever = conventions.lever_arm == LeverArm::diameter_ratio ? h : radius;
        ContactGeometry<D> geometry{normal,
                                    separation,
                                    mirror ? 0.5 * inverse_h : inverse_h,  // 1/(2h) exactly
                                    shape,
                                    cutoff_ratio_ * shape.sigma,
                                    p.mass[i],  // m_eff = m_i (SPEC §4)
                                    p.velocity[i] + cross(p.angular_velocity[i], lever * normal) -
                                        patches[contact.patch].velocity_at(contact.point)};
        if constexpr (Rolling::kTorque) {
          // A sphere rolls on a wall about the contact point at R_i from its centre, with either
          // wall model (the mirror image's R* = R_i/2 is the normal law's).
          geometry.relative_spin = p.angular_velocity[i] - patches[contact.patch].spin;
          geometry.rolling_radius = radius;
          geometry.rolling_inertia = p.mass[i] * p.diameter[i] * p.diameter[i];
        }
        fresh.patch[c] = static_cast<std::int32_t>(contact.patch);  // its δ_t comes with the batch
        const std::size_t m = patch_material_[contact.patch];
        owners_of[m][batches[m].count] = {static_cast<std::uint32_t>(i), c, contact.patch, contact.point, lever};
        batches[m].add(geometry, displacement, spring, bond);
      }
      old = fresh;  // contacts not seen this step have ended: their histories go
      for (std::size_t m = 0; m < materials; ++m)
        if (batches[m].count + WallHistory<D>::kCapacity > ContactBatch<D>::kCapacity) flush(m);  // room for the next
    }
    for (std::size_t m = 0; m < materials; ++m) flush(m);
    thread_counters_[t].merge(counters);
  });
  if (domain_.comm().any(overfull.load(std::memory_order_relaxed)))  // every rank stops, not only the one that found it
    throw SimulationError(fmt::format("t = {:.4f}: a particle touches more than {} wall patches at once", time_,
                                      WallHistory<D>::kCapacity));
}

// The wall patches each particle may touch before the next neighbour rebuild: those within its
// reach plus the skin. Between rebuilds a particle moves less than half the skin from where
// the list was built, and this is found at that build or later, so less than the skin from
// here. Removal (renumbering) and a rebuild make it anew. Up to 64 patches (one bit each).
// A particle with none cannot touch a wall before then: its wall histories end here. A fixed
// particle has none: a wall cannot move it (and its wall force would count in the wall stress).
template <int D>
void Engine<D>::find_wall_candidates() {
  Particles<D>& p = particles_;
  const auto& patches = container_.patches;
  const std::size_t n = owned();
  wall_candidates_revision_ = neighbors_.revision();
  const double skin = neighbors_.skin();
  if (patches.size() > 64) {
    find_listed_wall_candidates();
    return;
  }
  wall_candidates_.resize(n);
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    const double reach = 0.5 * cutoff_ratio_ * p.diameter[i] + skin + wall_bond_reach_;
    std::uint64_t near = 0;
    for (std::size_t w = 0; w < (p.fixed[i] ? 0 : patches.size()); ++w)
      if (patches[w].may_touch(p.position[i], reach) && norm2(patches[w].nearest(p.position[i]) - p.position[i]) < reach * reach)
        near |= std::uint64_t{1} << w;
    wall_candidates_[i] = near;
    if (!near && !p.wall_history[i].empty()) p.wall_history[i] = {};
  }
  near_wall_.clear();
  for (std::size_t i = 0; i < n; ++i)
    if (wall_candidates_[i]) near_wall_.push_back(static_cast<std::uint32_t>(i));
}

// Beyond 64 patches (a mesh's triangles): each particle's candidates listed, from the patches
// of its cell in a grid over the walls (made again when a larger particle needs a wider reach).
template <int D>
void Engine<D>::find_listed_wall_candidates() {
  Particles<D>& p = particles_;
  const auto& patches = container_.patches;
  const std::size_t n = owned();
  const double skin = neighbors_.skin();
  double widest = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    widest = std::max(widest, 0.5 * cutoff_ratio_ * p.diameter[i] + skin + wall_bond_reach_);
  if (patch_grid_.empty() || patch_grid_stale_ || widest > patch_grid_.reach())
    patch_grid_ = PatchGrid<D>(patches, std::max(widest, 0.5 * cutoff_ratio_ + skin + wall_bond_reach_));
  patch_grid_stale_ = false;
  near_wall_.clear();
  candidate_start_.assign(1, 0);
  candidate_patches_.clear();
  for (std::size_t i = 0; i < n; ++i) {
    const double reach = 0.5 * cutoff_ratio_ * p.diameter[i] + skin + wall_bond_reach_;
    const std::size_t before = candidate_patches_.size();
    for (const std::uint32_t w : p.fixed[i] ? std::span<const std::uint32_t>() : patch_grid_.near(p.position[i]))
      if (patches[w].may_touch(p.position[i], reach) && norm2(patches[w].nearest(p.position[i]) - p.position[i]) < reach * reach)
        candidate_patches_.push_back(w);
    if (candidate_patches_.size() == before) {
      if (!p.wall_history[i].empty()) p.wall_history[i] = {};
      continue;
    }
    near_wall_.push_back(static_cast<std::uint32_t>(i));
    candidate_start_.push_back(static_cast<std::uint32_t>(candidate_patches_.size()));
  }
}

template void Engine<2>::slide_gate(const Vec<2>&);
template void Engine<3>::slide_gate(const Vec<3>&);
template void Engine<2>::give_gate_velocity();
template void Engine<3>::give_gate_velocity();
template void Engine<2>::set_up_moving_walls();
template void Engine<3>::set_up_moving_walls();
template void Engine<2>::set_wall_motions(std::vector<NamedMotion>);
template void Engine<3>::set_wall_motions(std::vector<NamedMotion>);
template void Engine<2>::translate_wall(const std::string&, const Vec<2>&);
template void Engine<3>::translate_wall(const std::string&, const Vec<3>&);
template void Engine<2>::place_moving_walls(double);
template void Engine<3>::place_moving_walls(double);
template Container<2> Engine<2>::container_as_built() const;
template Container<3> Engine<3>::container_as_built() const;
template void Engine<2>::move_walls();
template void Engine<3>::move_walls();
template void Engine<2>::place_gate();
template void Engine<3>::place_gate();
template void Engine<2>::move_gate(double);
template void Engine<3>::move_gate(double);
template void Engine<2>::wall_pass();
template void Engine<3>::wall_pass();

}  // namespace hopperdem
