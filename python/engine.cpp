// hopperdem.Engine (issue 31): the engine itself, for experiments of one's own. Particles are
// placed by hand, removed, pushed and moved from Python, in the scenario's container with its
// contact model, gravity and time step; nothing of filling, gates opening or outlets happens
// unless asked. The same Engine<D> the fill-settle-discharge Simulation runs on.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string_view>
#include <unordered_map>

#include "common.hpp"
#include "hopperdem/io/archive.hpp"
#include "hopperdem/io/checkpoint.hpp"
#include "hopperdem/session/run_files.hpp"
#include "hopperdem/sim/simulation.hpp"
#include "hopperdem/sim/time_step.hpp"

namespace hopperdem::python {
namespace {

// A numpy argument as rows of `width` doubles, one per particle (`count` of them, or read from
// the argument when count is 0): (n, width), or one row (width,) given to all; width 1 also
// takes a scalar. `what` names the argument in errors.
std::vector<double> rows_of(const py::handle& value, std::size_t& count, std::size_t width, const char* call,
                            const char* what) {
  py::array_t<double, py::array::c_style | py::array::forcecast> array;
  try {
    array = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(value);
  } catch (const py::error_already_set&) {
  }
  if (!array) throw InputError(fmt::format("Engine.{}: {} = {} is not an array of numbers", call, what,
                                           std::string(py::repr(value))));
  const auto shape = [&] {
    std::vector<std::string> sizes;
    for (py::ssize_t k = 0; k < array.ndim(); ++k) sizes.push_back(std::to_string(array.shape(k)));
    return fmt::format("({}{})", fmt::join(sizes, ", "), sizes.size() == 1 ? "," : "");
  };
  const bool one_row = (width == 1 && array.ndim() == 0) || (width > 1 && array.ndim() == 1);
  const bool many = (width == 1 && array.ndim() == 1) || (width > 1 && array.ndim() == 2 && array.shape(1) == static_cast<py::ssize_t>(width));
  if (one_row && (width == 1 || array.shape(0) == static_cast<py::ssize_t>(width))) {
    if (count == 0) count = 1;
    std::vector<double> out;
    for (std::size_t i = 0; i < count; ++i) out.insert(out.end(), array.data(), array.data() + width);
    return out;
  }
  if (!many)
    throw InputError(fmt::format("Engine.{}: {} has shape {}; it takes {} (one per particle) or {}", call, what,
                                 shape(), width == 1 ? "(n,)" : fmt::format("(n, {})", width),
                                 width == 1 ? "a number" : fmt::format("({},) for all", width)));
  const auto n = static_cast<std::size_t>(array.shape(0));
  if (count != 0 && n != count)
    throw InputError(fmt::format("Engine.{}: {} has {} rows for {} particles", call, what, n, count));
  count = n;
  return {array.data(), array.data() + n * width};
}

template <int D>
class EngineOf {
public:
  EngineOf(const io::Scenario& scenario, const EngineSettings& settings) : scenario_(scenario), engine_(settings) {
    engine_.record_contacts(Engine<D>::Recording::walls);
  }

  Engine<D>& engine() { return engine_; }
  const Engine<D>& engine() const { return engine_; }
  const Settings& settings() const { return scenario_.settings; }

  py::array_t<std::uint64_t> add(const py::object& position, const py::object& diameter, const py::object& velocity,
                                 const py::object& angular_velocity, const py::object& species, const py::object& fixed,
                                 double max_overlap, ParticleId& next_id) {
    std::size_t n = 0;
    const std::vector<double> x = rows_of(position, n, D, "add_particles", "position");
    const std::vector<double> d = rows_of(diameter, n, 1, "add_particles", "diameter");
    const std::vector<double> v = velocity.is_none() ? std::vector<double>(n * D, 0.0) : rows_of(velocity, n, D, "add_particles", "velocity");
    constexpr std::size_t spin_width = D == 2 ? 1 : 3;
    const std::vector<double> w = angular_velocity.is_none() ? std::vector<double>(n * spin_width, 0.0)
                                                             : rows_of(angular_velocity, n, spin_width, "add_particles", "angular_velocity");
    const std::vector<double> s = species.is_none() ? std::vector<double>(n, 0.0) : rows_of(species, n, 1, "add_particles", "species");
    const std::vector<double> f = fixed.is_none() ? std::vector<double>(n, 0.0) : rows_of(fixed, n, 1, "add_particles", "fixed");
    if (!(max_overlap >= 0.0 && max_overlap < 1.0))
      throw InputError(fmt::format("Engine.add_particles: max_overlap = {} is not allowed (allowed: 0 <= max_overlap < "
                                   "1, a fraction of the smaller diameter)",
                                   max_overlap));
    auto at = [&](std::size_t k) {
      Vec<D> p;
      for (int c = 0; c < D; ++c) p[c] = x[k * D + c];
      return p;
    };
    auto velocity_at = [&](std::size_t k) {
      Vec<D> u;
      for (int c = 0; c < D; ++c) u[c] = v[k * D + c];
      return u;
    };
    const Settings& st = settings();
    const double smallest = st.sizes.smallest(), fastest = impact_speed(st);
    const std::size_t kinds = st.sizes.kind == SizeKind::discrete ? st.sizes.sizes.size() : 65536;
    const Container<D>& container = engine_.container();
    for (std::size_t k = 0; k < n; ++k) {
      const Vec<D> p = at(k);
      auto finite = [&](const double* first, std::size_t count, const char* what) {
        for (std::size_t c = 0; c < count; ++c)
          if (!std::isfinite(first[c]))
            throw InputError(fmt::format("Engine.add_particles: particle {}'s {} ({}) is not finite", k, what,
                                         fmt::join(first, first + count, ", ")));
      };
      finite(&x[k * D], D, "position");
      finite(&v[k * D], D, "velocity");
      finite(&w[k * spin_width], spin_width, "angular_velocity");
      finite(&d[k], 1, "diameter");
      if (!(d[k] >= smallest * (1.0 - 1e-12) && d[k] <= 1.0))
        throw InputError(fmt::format("Engine.add_particles: particle {}'s diameter {} is outside [{}, 1], the sizes "
                                     "this scenario's time step and neighbour grid are made for (the largest "
                                     "diameter is the unit of length; particles.sizes or particles.polydispersity "
                                     "set the smallest)",
                                     k, d[k], smallest));
      if (!(s[k] >= 0 && s[k] < static_cast<double>(kinds) && s[k] == std::floor(s[k])))
        throw InputError(fmt::format("Engine.add_particles: particle {}'s species {} is not allowed (allowed: a whole "
                                     "number from 0 to {}{})",
                                     k, s[k], kinds - 1,
                                     kinds == 65536 ? "" : ", one of the mixture's particles.sizes"));
      if (f[k] != 0.0 && f[k] != 1.0)
        throw InputError(fmt::format("Engine.add_particles: particle {}'s fixed = {} is not True or False", k, f[k]));
      const double speed = norm(velocity_at(k));
      if (speed > fastest)
        throw InputError(fmt::format("Engine.add_particles: particle {}'s speed {:.4g} sqrt(g sigma) is faster than "
                                     "the fastest impact this scenario's time step is checked for, {:.4g} (from "
                                     "its filling's highest fall and fill.initial_speed = {}): give the scenario "
                                     "fill.initial_speed = {:.4g} or more, so that the step is made for it",
                                     k, speed, fastest, st.fill.initial_speed, speed));
      if (!container.contains(p, 0.0) || p[D - 1] < 0.0)
        throw InputError(fmt::format("Engine.add_particles: particle {} at ({}) lies outside the container", k,
                                     fmt::join(p.c, ", ")));
      for (const WallPatch<D>& patch : container.patches) {
        if (!patch.active) continue;
        const double overlap = 0.5 * d[k] - norm(p - patch.nearest(p));
        if (overlap > max_overlap * d[k])
          throw InputError(fmt::format("Engine.add_particles: particle {} at ({}) overlaps the wall '{}' by {:.3g} "
                                       "of its diameter, more than max_overlap = {}",
                                       k, fmt::join(p.c, ", "), patch.name, overlap / d[k], max_overlap));
      }
    }
    check_overlaps(x, d, n, max_overlap);

    py::array_t<std::uint64_t> ids(static_cast<py::ssize_t>(n));
    auto out = ids.mutable_unchecked<1>();
    for (std::size_t k = 0; k < n; ++k) {
      Spin<D> spin{};
      if constexpr (D == 2) spin = w[k];
      else spin = Vec3{{w[3 * k], w[3 * k + 1], w[3 * k + 2]}};
      const ParticleId id = next_id++;
      engine_.add_particle(id, at(k), velocity_at(k), spin, d[k], static_cast<int>(s[k]), {}, f[k] != 0.0);
      if (f[k] != 0.0) {  // held by no force, moving as given: a prescribed motion
        engine_.particles().velocity.back() = velocity_at(k);
        engine_.particles().angular_velocity.back() = spin;
      }
      out(static_cast<py::ssize_t>(k)) = id;
    }
    return ids;
  }

  // Each id's slot; InputError for one not held.
  std::vector<std::size_t> slots(const std::vector<ParticleId>& ids, const char* call) const {
    std::unordered_map<ParticleId, std::size_t> slot_of;
    const Particles<D>& p = engine_.particles();
    for (std::size_t i = 0; i < p.size(); ++i) slot_of.emplace(p.id[i], i);
    std::vector<std::size_t> out;
    for (const ParticleId id : ids) {
      const auto found = slot_of.find(id);
      if (found == slot_of.end())
        throw InputError(fmt::format("Engine.{}: no particle has id {} (never added, or removed)", call, id));
      out.push_back(found->second);
    }
    return out;
  }

private:
  // No two particles, new or held, overlap by more than max_overlap of the smaller diameter:
  // the pairs are found on a grid of unit cells (the largest diameter is 1).
  void check_overlaps(const std::vector<double>& x, const std::vector<double>& d, std::size_t n, double max_overlap) const {
    const Particles<D>& held = engine_.particles();
    const std::size_t old = engine_.owned();
    auto position = [&](std::size_t i) {
      Vec<D> p;
      for (int c = 0; c < D; ++c) p[c] = i < old ? held.position[i][c] : x[(i - old) * D + c];
      return p;
    };
    auto diameter = [&](std::size_t i) { return i < old ? held.diameter[i] : d[i - old]; };
    auto cell = [](const Vec<D>& p) {
      std::array<std::int64_t, 3> c{};
      for (int k = 0; k < D; ++k) c[k] = static_cast<std::int64_t>(std::floor(p[k]));
      return c;
    };
    auto key = [](const std::array<std::int64_t, 3>& c) {
      return static_cast<std::uint64_t>(c[0] & 0x1fffff) | (static_cast<std::uint64_t>(c[1] & 0x1fffff) << 21) |
             (static_cast<std::uint64_t>(c[2] & 0x1fffff) << 42);
    };
    std::unordered_map<std::uint64_t, std::vector<std::size_t>> grid;
    for (std::size_t i = 0; i < old + n; ++i) grid[key(cell(position(i)))].push_back(i);
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t i = old + k;
      const Vec<D> p = position(i);
      const auto home = cell(p);
      std::array<std::int64_t, 3> c = home;
      for (c[0] = home[0] - 1; c[0] <= home[0] + 1; ++c[0])
        for (c[1] = home[1] - 1; c[1] <= home[1] + 1; ++c[1])
          for (c[2] = D == 3 ? home[2] - 1 : 0; c[2] <= (D == 3 ? home[2] + 1 : 0); ++c[2]) {
            const auto found = grid.find(key(c));
            if (found == grid.end()) continue;
            for (const std::size_t j : found->second) {
              if (j == i || (j > i && j >= old)) continue;  // each new pair once
              const double overlap = 0.5 * (diameter(i) + diameter(j)) - norm(p - position(j));
              if (overlap > max_overlap * std::min(diameter(i), diameter(j)))
                throw InputError(fmt::format(
                    "Engine.add_particles: particle {} at ({}) overlaps {} by {:.3g} of the smaller diameter, more "
                    "than max_overlap = {} (a bed from a file overlaps by about 0.001-0.01; raise max_overlap to "
                    "take it)",
                    k, fmt::join(p.c, ", "),
                    j < old ? fmt::format("the particle of id {}", held.id[j]) : fmt::format("particle {}", j - old),
                    overlap / std::min(diameter(i), diameter(j)), max_overlap));
            }
          }
    }
  }

  io::Scenario scenario_;
  Engine<D> engine_;
};

class PyEngine {
  // f(the EngineOf<D>), D the scenario's dimension
  template <class F>
  decltype(auto) with(F&& f) {
    return engine2_ ? f(*engine2_) : f(*engine3_);
  }
  template <class F>
  decltype(auto) with(F&& f) const {
    return engine2_ ? f(std::as_const(*engine2_)) : f(std::as_const(*engine3_));
  }

  // While one Python thread steps (the GIL released), another must neither change the engine
  // nor look into the arrays it is changing.
  void check_not_stepping(const char* what) const {
    if (stepping_)
      throw std::runtime_error(fmt::format("Engine.{}: the engine is stepping in another thread; look at it in a "
                                           "callback or once step() has returned",
                                           what));
  }

public:
  PyEngine(const PyScenario& scenario, std::optional<int> threads) : PyEngine(in_one_process(scenario.resolved()), threads) {}

  // Engine.load: the engine as it was saved by checkpoint(), bit for bit.
  static std::unique_ptr<PyEngine> load(const fs::path& path, std::optional<int> threads) {
    in_one_process(path);
    const io::CheckpointFile file = io::read_checkpoint(path);
    io::ArchiveReader saved(file.payload(), path.string());
    std::string mark, version, settings, source, base;
    saved(mark);
    if (mark != io::kEngineCheckpointMark)
      throw CheckpointError(fmt::format("'{}' is a run's checkpoint, not an engine's: resume it with "
                                        "hopperdem.Simulation.resume or `hopperdem resume`",
                                        path.string()));
    saved(version);
    if (version != HOPPERDEM_VERSION)
      throw CheckpointError(fmt::format("checkpoint '{}' was written by hopperdem {}; this is {}, whose results could "
                                        "differ: load it with hopperdem {}",
                                        path.string(), version, HOPPERDEM_VERSION, version));
    saved(settings);
    saved(source);
    saved(base);
    io::Scenario scenario = io::parse_scenario(settings, source + " (as saved in " + path.string() + ")", {}, base);
    if (scenario.settings.dimension != file.dimension) saved.fail("a scenario of another dimension");
    auto engine = std::unique_ptr<PyEngine>(new PyEngine(scenario, threads));
    engine->transfer(saved);
    if (!saved.at_end()) saved.fail("bytes after the engine's state");
    return engine;
  }

  void checkpoint(const fs::path& path) {
    check_not_stepping("checkpoint");
    io::CheckpointWriter file(path, dimension());
    io::ArchiveWriter archive([&](std::string_view piece) { file.append(piece); });
    std::string mark(io::kEngineCheckpointMark), version = HOPPERDEM_VERSION, settings = io::resolved_as_toml(scenario_),
                source = scenario_.source, base = scenario_base_directory(scenario_).string();
    archive(mark);
    archive(version);
    archive(settings);
    archive(source);
    archive(base);
    transfer(archive);
    archive.flush();
    file.finish();
  }

  int dimension() const { return scenario_.settings.dimension; }

  py::array_t<std::uint64_t> add_particles(const py::object& position, const py::object& diameter,
                                           const py::object& velocity, const py::object& angular_velocity,
                                           const py::object& species, const py::object& fixed, double max_overlap) {
    check_not_stepping("add_particles");
    views_.release();
    return with([&](auto& e) { return e.add(position, diameter, velocity, angular_velocity, species, fixed, max_overlap, next_id_); });
  }

  void remove_particles(const std::vector<ParticleId>& ids) {
    check_not_stepping("remove_particles");
    views_.release();
    with([&](auto& e) {
      auto& engine = e.engine();
      std::vector<char> remove(engine.particles().size(), 0);
      for (const std::size_t slot : e.slots(ids, "remove_particles")) remove[slot] = 1;
      for (const ParticleId id : ids) engine.set_external_force(id, {});
      engine.remove_flagged(remove);
    });
  }

  std::vector<std::size_t> rows(const std::vector<ParticleId>& ids) const {
    return with([&](const auto& e) { return e.slots(ids, "rows"); });
  }

  void set_velocities(const std::vector<ParticleId>& ids, const py::object& velocity, const py::object& angular_velocity) {
    check_not_stepping("set_velocities");
    views_.release();
    with([&](auto& e) {
      constexpr int D = std::remove_cvref_t<decltype(e.engine())>::kDimension;
      auto& p = e.engine().particles();
      const std::vector<std::size_t> slots = e.slots(ids, "set_velocities");
      std::size_t n = slots.size();
      if (!velocity.is_none()) {
        const std::vector<double> v = rows_of(velocity, n, D, "set_velocities", "velocity");
        const double fastest = impact_speed(e.settings());
        for (std::size_t k = 0; k < slots.size(); ++k) {
          Vec<D> u;
          for (int c = 0; c < D; ++c) u[c] = v[k * D + c];
          if (!std::isfinite(norm2(u)) || norm(u) > fastest)
            throw InputError(fmt::format("Engine.set_velocities: particle {}'s velocity ({}) is not finite or faster "
                                         "than the fastest impact the time step is checked for, {:.4g} sqrt(g sigma) "
                                         "(fill.initial_speed raises it)",
                                         ids[k], fmt::join(u.c, ", "), fastest));
          p.velocity[slots[k]] = u;
        }
      }
      if (!angular_velocity.is_none()) {
        constexpr std::size_t width = D == 2 ? 1 : 3;
        const std::vector<double> w = rows_of(angular_velocity, n, width, "set_velocities", "angular_velocity");
        for (std::size_t k = 0; k < slots.size(); ++k) {
          if constexpr (D == 2) p.angular_velocity[slots[k]] = w[k];
          else p.angular_velocity[slots[k]] = Vec3{{w[3 * k], w[3 * k + 1], w[3 * k + 2]}};
        }
      }
    });
  }

  void set_external_forces(const std::vector<ParticleId>& ids, const py::object& forces) {
    check_not_stepping("set_external_forces");
    with([&](auto& e) {
      constexpr int D = std::remove_cvref_t<decltype(e.engine())>::kDimension;
      e.slots(ids, "set_external_forces");  // every id held
      std::size_t n = ids.size();
      const std::vector<double> f = rows_of(forces, n, D, "set_external_forces", "force");
      for (std::size_t k = 0; k < ids.size(); ++k) {
        Vec<D> force;
        for (int c = 0; c < D; ++c) force[c] = f[k * D + c];
        if (!std::isfinite(norm2(force)))
          throw InputError(fmt::format("Engine.set_external_forces: the force on particle {} is not finite", ids[k]));
        e.engine().set_external_force(ids[k], force);
      }
    });
  }

  void move_wall(const std::string& name, const std::vector<double>& velocity) {
    check_not_stepping("move_wall");
    with([&](auto& e) {
      constexpr int D = std::remove_cvref_t<decltype(e.engine())>::kDimension;
      if (velocity.size() != D)
        throw InputError(fmt::format("Engine.move_wall: a velocity of {} components for a {}D engine", velocity.size(), D));
      Vec<D> v;
      for (int c = 0; c < D; ++c) v[c] = velocity[c];
      const double fastest = impact_speed(e.settings());
      if (!std::isfinite(norm2(v)) || norm(v) > fastest)
        throw InputError(fmt::format("Engine.move_wall: the velocity ({}) is not finite or faster than the fastest "
                                     "impact the time step is checked for, {:.4g} sqrt(g sigma) (give the wall a "
                                     "motion of that speed in the scenario, or raise fill.initial_speed)",
                                     fmt::join(velocity, ", "), fastest));
      e.engine().translate_wall(name, v);
    });
  }

  void open_gate() {
    check_not_stepping("open_gate");
    with([](auto& e) {
      for (auto& patch : e.engine().container().patches)
        if (patch.is_gate) patch.active = false;
    });
  }

  // n steps, the GIL released, back in Python every 50 ms for Ctrl-C (which stops at the end
  // of a step, the engine intact) and every `every` steps for the callback (False stops).
  void step(std::uint64_t n, const py::object& callback, std::uint64_t every) {
    if (every == 0) throw py::value_error("every must be at least 1");
    check_not_stepping("step");
    views_.release();
    std::uint64_t done = 0;
    while (done < n) {
      bool call_back = false;
      {
        stepping_ = true;
        const struct Done {
          bool& flag;
          ~Done() { flag = false; }
        } done_stepping{stepping_};
        py::gil_scoped_release unlocked;
        const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(50);
        with([&](auto& e) {
          auto& engine = e.engine();
          using Recording = typename std::remove_cvref_t<decltype(engine)>::Recording;
          engine.record_contacts(record_all_ ? Recording::all : Recording::walls);
          if (!started_) {
            engine.start();
            started_ = true;
          }
          do {
            engine.step();
            ++done;
            call_back = !callback.is_none() && done % every == 0;
          } while (!call_back && done < n && std::chrono::steady_clock::now() < until);
        });
      }
      if (PyErr_CheckSignals() != 0) throw py::error_already_set();
      if (call_back) {
        const py::object result = callback(py::cast(this, py::return_value_policy::reference));
        views_.release();
        if (result.is(py::bool_(false))) break;
      }
    }
  }

  template <class T>
  py::object view(std::vector<T>& field, const char* dtype, bool vector_rows) {
    const auto n = static_cast<py::ssize_t>(field.size());
    constexpr auto width = static_cast<py::ssize_t>(sizeof(T) / sizeof(double));
    py::object owner = py::cast(this, py::return_value_policy::reference);
    if (vector_rows && width > 1)
      return views_.view(owner, field, py::dtype(dtype), {n, width}, {static_cast<py::ssize_t>(sizeof(T)), 8});
    return views_.view(owner, field, py::dtype(dtype), {n}, {static_cast<py::ssize_t>(sizeof(T))});
  }
  template <class Field>
  py::object array(Field field, const char* dtype) {
    check_not_stepping("its arrays");
    return with([&](auto& e) { return view(field(e.engine().particles()), dtype, true); });
  }

  py::object contacts() {
    check_not_stepping("contacts");
    if (!record_all_)
      throw InputError("Engine.contacts: the contacts are listed only while engine.record_contacts is True (set it "
                       "before the steps whose contacts you want: listing them takes the one-at-a-time pass)");
    return with([&](auto& e) -> py::object {
      constexpr int D = std::remove_cvref_t<decltype(e.engine())>::kDimension;
      auto& records = const_cast<std::vector<ContactRecord<D>>&>(e.engine().contact_records());
      py::object owner = py::cast(this, py::return_value_policy::reference);
      return views_.view(owner, records, contact_dtype<D>(), {static_cast<py::ssize_t>(records.size())},
                         {static_cast<py::ssize_t>(sizeof(ContactRecord<D>))});
    });
  }

  // The force the particles exert on each wall (the patches of one name together), from the
  // last force pass.
  py::dict wall_forces() const {
    check_not_stepping("wall_forces");
    return with([](const auto& e) {
      const auto& engine = e.engine();
      constexpr int D = std::remove_cvref_t<decltype(engine)>::kDimension;
      std::vector<std::pair<std::string, Vec<D>>> totals;
      for (const auto& patch : engine.container().patches)
        if (std::none_of(totals.begin(), totals.end(), [&](const auto& t) { return t.first == patch.name; }))
          totals.push_back({patch.name, Vec<D>{}});
      for (const ContactRecord<D>& r : engine.contact_records()) {
        if (!r.wall) continue;
        const std::string& name = engine.container().patches[r.b].name;
        for (auto& [wall, force] : totals)
          if (wall == name) force -= r.force_on_a;
      }
      py::dict out;
      for (const auto& [wall, force] : totals) out[py::str(wall)] = py::array_t<double>(D, force.c.data());
      return out;
    });
  }

  py::dict energy() const {
    return with([](const auto& e) {
      const auto& engine = e.engine();
      py::dict out;
      out["translational"] = engine.translational_kinetic_energy();
      out["rotational"] = engine.rotational_kinetic_energy();
      out["gravitational"] = engine.gravitational_potential_energy();
      out["elastic"] = engine.elastic_energy();
      return out;
    });
  }

  double time() const { return with([](const auto& e) { return e.engine().time(); }); }
  std::uint64_t step_count() const { return with([](const auto& e) { return e.engine().step_count(); }); }
  double time_step() const { return scenario_.settings.step; }
  std::size_t size() const { return with([](const auto& e) { return e.engine().particles().size(); }); }
  std::vector<std::string> walls() const {
    return with([](const auto& e) {
      std::vector<std::string> names;
      for (const auto& patch : e.engine().container().patches)
        if (std::find(names.begin(), names.end(), patch.name) == names.end()) names.push_back(patch.name);
      return names;
    });
  }
  bool record_contacts() const { return record_all_; }
  void set_record_contacts(bool on) { record_all_ = on; }
  py::object scenario_settings() const { return to_python(json::parse(io::resolved_as_json(scenario_))); }
  std::string repr() const {
    return fmt::format("<hopperdem.Engine {}D, t = {:.4g}, {} particles>", dimension(), time(), size());
  }

private:
  PyEngine(const io::Scenario& scenario, std::optional<int> threads) : scenario_(scenario) {
    EngineSettings settings = engine_settings(scenario.settings);
    if (threads) {
      if (*threads < 0 || *threads > 1024)
        throw InputError(fmt::format("Engine: threads = {} is not allowed (allowed: 1 to 1024, or 0: every core)", *threads));
      settings.threads = *threads;
    }
    if (scenario.settings.dimension == 2) engine2_ = std::make_unique<EngineOf<2>>(scenario, settings);
    else engine3_ = std::make_unique<EngineOf<3>>(scenario, settings);
  }

  // What carries the engine from one step to the next, and what Python set on it.
  template <class Archive>
  void transfer(Archive& archive) {
    archive(next_id_);
    archive.bounded(started_, 2);
    archive.bounded(record_all_, 2);
    with([&](auto& e) {
      auto& engine = e.engine();
      constexpr int D = std::remove_cvref_t<decltype(engine)>::kDimension;
      std::vector<char> gate;  // open_gate()
      for (const auto& patch : engine.container().patches) gate.push_back(patch.is_gate && !patch.active);
      archive(gate);
      std::vector<std::string> walls;
      std::vector<WallMotion> motions;
      for (const NamedMotion& named : engine.wall_motions()) {
        walls.push_back(named.wall);
        motions.push_back(named.motion);
      }
      archive(walls);
      archive(motions);
      std::vector<ParticleId> pushed;
      std::vector<Vec<D>> forces;
      for (const auto& [id, force] : engine.external_forces()) {
        pushed.push_back(id);
        forces.push_back(force);
      }
      archive(pushed);
      archive(forces);
      if constexpr (Archive::loading) {
        if (gate.size() != engine.container().patches.size() || walls.size() != motions.size() ||
            pushed.size() != forces.size())
          archive.fail("an engine's settings of another container");
        for (std::size_t w = 0; w < gate.size(); ++w)
          if (gate[w]) engine.container().patches[w].active = false;
        std::vector<NamedMotion> named;
        for (std::size_t m = 0; m < walls.size(); ++m) {
          if (static_cast<unsigned>(motions[m].kind) >= kMotionKindNames.size()) archive.fail("a wall motion of no kind");
          named.push_back({walls[m], motions[m]});
        }
        engine.set_wall_motions(std::move(named));  // before the engine's state, which places the walls
        for (std::size_t k = 0; k < pushed.size(); ++k) engine.set_external_force(pushed[k], forces[k]);
      }
      engine.transfer(archive);
    });
  }

  io::Scenario scenario_;
  std::unique_ptr<EngineOf<2>> engine2_;
  std::unique_ptr<EngineOf<3>> engine3_;
  ParticleId next_id_ = 0;
  bool started_ = false;     // its first step computes the forces of the configuration first
  bool record_all_ = false;  // every contact recorded (contacts), else the wall contacts (wall_forces)
  bool stepping_ = false;
  ViewKeeper views_;
};

}  // namespace

void bind_engine(py::module_& m) {
  const char* ids_help = "ids: the particles' ids (as add_particles returned them)";
  py::class_<PyEngine>(m, "Engine",
                       "The engine itself, for an experiment of one's own: the scenario's container, contact model, "
                       "gravity and time step, particles added, moved and pushed from Python (docs/python.md)")
      .def(py::init<const PyScenario&, std::optional<int>>(), py::arg("scenario"), py::kw_only(),
           py::arg("threads") = py::none(), "threads: OpenMP threads (default: the scenario's simulation.threads)")
      .def_static("load", &PyEngine::load, py::arg("path"), py::kw_only(), py::arg("threads") = py::none(),
                  "The engine saved by checkpoint(path), to go on bit for bit")
      .def("checkpoint", &PyEngine::checkpoint, py::arg("path"), "Saves the whole state (Engine.load)")
      .def("add_particles", &PyEngine::add_particles, py::arg("position"), py::arg("diameter") = 1.0,
           py::arg("velocity") = py::none(), py::arg("angular_velocity") = py::none(), py::arg("species") = py::none(),
           py::kw_only(), py::arg("fixed") = false, py::arg("max_overlap") = 0.01,
           "Adds particles: position (n, D); diameter, velocity, angular_velocity (2D: (n,), 3D: (n, 3)), species "
           "and fixed per particle or one for all. A fixed particle feels no force and moves at its velocity (a "
           "prescribed motion). Returns the new ids. InputError (none added) for a value not finite, a diameter "
           "outside the scenario's sizes, a species it has not, a speed its time step is not made for, a particle "
           "outside the container, or one overlapping a wall or another by more than max_overlap of the smaller "
           "diameter")
      .def("remove_particles", &PyEngine::remove_particles, py::arg("ids"), ids_help)
      .def("rows", &PyEngine::rows, py::arg("ids"), "The rows of the arrays (positions, ...) that hold these ids")
      .def("set_velocities", &PyEngine::set_velocities, py::arg("ids"), py::arg("velocity") = py::none(),
           py::arg("angular_velocity") = py::none(),
           "Sets the particles' velocities (a fixed particle then moves at it, whatever pushes it)")
      .def("set_external_forces", &PyEngine::set_external_forces, py::arg("ids"), py::arg("force"),
           "A force on each particle, added to gravity and its contacts at every step from the next on (zero "
           "removes it)")
      .def("move_wall", &PyEngine::move_wall, py::arg("name"), py::arg("velocity"),
           "Translates the wall of this name (Engine.walls) at `velocity` from now on, from where it stands; "
           "[0, 0] stops it")
      .def("open_gate", &PyEngine::open_gate, "Takes the container's gate away (the hopper's outlet opens)")
      .def("step", &PyEngine::step, py::arg("n") = 1, py::kw_only(), py::arg("callback") = py::none(),
           py::arg("every") = 1, "n time steps; callback(engine) every `every` steps, returning False stops")
      .def_property_readonly("ids", [](PyEngine& e) { return e.array([](auto& p) -> auto& { return p.id; }, "u8"); })
      .def_property_readonly("positions",
                             [](PyEngine& e) { return e.array([](auto& p) -> auto& { return p.position; }, "f8"); })
      .def_property_readonly("velocities",
                             [](PyEngine& e) { return e.array([](auto& p) -> auto& { return p.velocity; }, "f8"); })
      .def_property_readonly(
          "angular_velocities",
          [](PyEngine& e) { return e.array([](auto& p) -> auto& { return p.angular_velocity; }, "f8"); })
      .def_property_readonly("forces", [](PyEngine& e) { return e.array([](auto& p) -> auto& { return p.force; }, "f8"); },
                             "Each particle's force of the last step: gravity, contacts and external forces")
      .def_property_readonly("torques",
                             [](PyEngine& e) { return e.array([](auto& p) -> auto& { return p.torque; }, "f8"); })
      .def_property_readonly("diameters",
                             [](PyEngine& e) { return e.array([](auto& p) -> auto& { return p.diameter; }, "f8"); })
      .def_property_readonly("masses", [](PyEngine& e) { return e.array([](auto& p) -> auto& { return p.mass; }, "f8"); })
      .def_property_readonly("species",
                             [](PyEngine& e) { return e.array([](auto& p) -> auto& { return p.species; }, "i4"); })
      .def_property_readonly("fixed", [](PyEngine& e) { return e.array([](auto& p) -> auto& { return p.fixed; }, "?"); })
      .def_property_readonly("contacts", &PyEngine::contacts,
                             "The last step's contacts, a structured array (record_contacts = True first)")
      .def_property("record_contacts", &PyEngine::record_contacts, &PyEngine::set_record_contacts,
                    "List every contact at each step (contacts); off, only the wall contacts (wall_forces)")
      .def("wall_forces", &PyEngine::wall_forces, "The force the particles exert on each wall, by name, at the last step")
      .def("energy", &PyEngine::energy, "Kinetic (translational, rotational), gravitational and elastic energy")
      .def_property_readonly("walls", &PyEngine::walls, "The container's walls, by name")
      .def_property_readonly("dimension", &PyEngine::dimension)
      .def_property_readonly("time", &PyEngine::time)
      .def_property_readonly("step_count", &PyEngine::step_count)
      .def_property_readonly("time_step", &PyEngine::time_step)
      .def_property_readonly("settings", &PyEngine::scenario_settings, "The scenario's settings, resolved")
      .def("__len__", &PyEngine::size)
      .def("__repr__", &PyEngine::repr);
  m.attr("Engine").attr("__module__") = "hopperdem";
}

}  // namespace hopperdem::python
