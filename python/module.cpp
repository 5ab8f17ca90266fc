// hopperdem's Python module (`import hopperdem`): scenarios checked as the command line checks
// them, the command line's run driven a step at a time, the engine itself (engine.cpp), and the
// engine's arrays as read-only numpy views. The Python-facing documentation is docs/python.md.
#include <chrono>
#include <cstdint>

#include "common.hpp"
#include "hopperdem/io/checkpoint.hpp"
#include "hopperdem/measure/theory.hpp"
#include "hopperdem/session/run.hpp"
#include "hopperdem/sim/simulation.hpp"

namespace hopperdem::python {
namespace {

template <class>
struct dimension_of;
template <int D>
struct dimension_of<Simulation<D>> {
  static constexpr int value = D;
};

py::dtype discharge_dtype() {
  using E = DischargeEvent;
  return structured({{"id", "u8", offsetof(E, id)},
                     {"time", "f8", offsetof(E, time)},
                     {"mass", "f8", offsetof(E, mass)},
                     {"inserted", "f8", offsetof(E, inserted)},
                     {"species", "i4", offsetof(E, species)}},
                    sizeof(E));
}

// The particles' arrays at one moment, each a read-only view (rows: the engine's slots).
struct ParticleArrays {
  py::object position, velocity, angular_velocity, diameter, mass, id, species, inserted, discharged;
  std::size_t count = 0;
};

struct StepLimits {
  std::function<bool(std::uint64_t)> more;  // another step after these many?
  std::function<bool(std::uint64_t)> last;  // is the step after these many the last?
};

class PySimulation {
  // f(the Simulation<D>), D the run's dimension
  template <class F>
  decltype(auto) with_simulation(F&& f) const {
    auto& session = const_cast<RunSession&>(session_);
    return session.dimension() == 2 ? f(std::as_const(session.simulation<2>()))
                                    : f(std::as_const(session.simulation<3>()));
  }
  template <class F>
  decltype(auto) with_simulation(F&& f) {
    return session_.dimension() == 2 ? f(session_.simulation<2>()) : f(session_.simulation<3>());
  }

public:
  PySimulation(const PyScenario& scenario, std::optional<fs::path> out, bool progress, double checkpoint_seconds,
               double checkpoint_interval)
      : session_(in_one_process(scenario.resolved()),
                 options(out, progress, checkpoint_seconds, checkpoint_interval, scenario.overrides())),
        out_(std::move(out)) {}

  // `path`: a run's folder (its checkpoint.bin; the run goes on there, as `hopperdem resume`)
  // or a checkpoint file (the outputs go to `out`, none without).
  static std::unique_ptr<PySimulation> resume(const fs::path& path, std::optional<fs::path> out, bool progress,
                                              double checkpoint_seconds, double checkpoint_interval) {
    in_one_process(path);
    if (fs::is_directory(path)) {
      if (out && fs::absolute(*out) != fs::absolute(path))
        throw InputError(fmt::format("Simulation.resume('{}', out='{}'): a run folder's run goes on in that folder; "
                                     "to go on elsewhere, resume its checkpoint file: "
                                     "Simulation.resume('{}', out='{}')",
                                     path.string(), out->string(), (path / "checkpoint.bin").string(), out->string()));
      RunSession session = RunSession::resume(options(path, progress, checkpoint_seconds, checkpoint_interval, {}));
      return std::unique_ptr<PySimulation>(new PySimulation(std::move(session), path));
    }
    RunSession session = RunSession::restore(io::read_checkpoint(path), path.string(),
                                             options(out, progress, checkpoint_seconds, checkpoint_interval, {}));
    return std::unique_ptr<PySimulation>(new PySimulation(std::move(session), std::move(out)));
  }

  bool step(std::uint64_t n, const py::object& callback, std::uint64_t every) {
    return drive({[n](std::uint64_t done) { return done < n; }, [n](std::uint64_t done) { return done + 1 == n; }},
                 callback, every);
  }
  bool run_until(double time, const py::object& callback, std::uint64_t every) {
    const double dt = session_.scenario().settings.step;
    return drive({[=, this](std::uint64_t) { return this->time() < time - 0.5 * dt; },
                  [=, this](std::uint64_t) { return this->time() + 1.5 * dt >= time; }},
                 callback, every);
  }
  py::object run(const py::object& callback, std::uint64_t every) {
    drive({[](std::uint64_t) { return true; }, [](std::uint64_t) { return false; }}, callback, every);
    return summary();
  }

  py::object summary() const {
    check_not_stepping("summary");
    return to_python(final_summary_ ? *final_summary_ : session_.summary());
  }
  // timeseries.csv so far, as a structured array (its columns as fields)
  py::object timeseries() const {
    check_not_stepping("timeseries");
    const py::module_ numpy = py::module_::import("numpy");
    const py::object text = py::module_::import("io").attr("StringIO")(session_.timeseries_csv());
    return numpy.attr("genfromtxt")(text, py::arg("delimiter") = ",", py::arg("names") = true,
                                    py::arg("dtype") = py::none(), py::arg("encoding") = "utf-8",
                                    py::arg("ndmin") = 1);
  }
  void checkpoint(const fs::path& file) {
    check_not_stepping("checkpoint");
    session_.checkpoint(file);
  }

  int dimension() const { return session_.dimension(); }
  bool finished() const { return final_summary_.has_value(); }
  double time() const {
    return with_simulation([](const auto& s) { return s.time(); });
  }
  std::uint64_t step_count() const {
    return with_simulation([](const auto& s) { return s.step_count(); });
  }
  std::string phase() const {
    return with_simulation([](const auto& s) { return std::string(phase_name(s.phase())); });
  }
  std::optional<fs::path> out() const { return out_; }
  py::object settings() const { return to_python(json::parse(io::resolved_as_json(session_.scenario()))); }

  ParticleArrays particles() {
    check_not_stepping("particles");
    return with_simulation([&](auto& s) {
      constexpr int D = dimension_of<std::remove_cvref_t<decltype(s)>>::value;
      Particles<D>& p = s.particles();
      const auto n = static_cast<py::ssize_t>(p.size());
      const py::ssize_t row = sizeof(Vec<D>), f8 = sizeof(double);
      ParticleArrays a;
      a.count = p.size();
      a.position = view(p.position, py::dtype("f8"), {n, D}, {row, f8});
      a.velocity = view(p.velocity, py::dtype("f8"), {n, D}, {row, f8});
      if constexpr (D == 2) a.angular_velocity = view(p.angular_velocity, py::dtype("f8"), {n}, {f8});
      else a.angular_velocity = view(p.angular_velocity, py::dtype("f8"), {n, 3}, {row, f8});
      a.diameter = view(p.diameter, py::dtype("f8"), {n}, {f8});
      a.mass = view(p.mass, py::dtype("f8"), {n}, {f8});
      a.id = view(p.id, py::dtype("u8"), {n}, {static_cast<py::ssize_t>(sizeof(ParticleId))});
      a.species = view(p.species, py::dtype("i4"), {n}, {static_cast<py::ssize_t>(sizeof(std::int32_t))});
      a.inserted = view(p.inserted, py::dtype("f8"), {n}, {f8});
      static_assert(sizeof(char) == sizeof(bool));  // the flags are 0 or 1: numpy's bools
      a.discharged = view(p.discharged, py::dtype("?"), {n}, {1});
      return a;
    });
  }
  py::object contacts() {
    check_not_stepping("contacts");
    return with_simulation([&](auto& s) -> py::object {
      constexpr int D = dimension_of<std::remove_cvref_t<decltype(s)>>::value;
      // the engine's own list: a view into it (contact_records() is const for the outputs)
      auto& records = const_cast<std::vector<ContactRecord<D>>&>(s.contact_records());
      const auto n = static_cast<py::ssize_t>(records.size());
      return view(records, contact_dtype<D>(), {n}, {static_cast<py::ssize_t>(sizeof(ContactRecord<D>))});
    });
  }
  py::object discharge() {
    check_not_stepping("discharge");
    return with_simulation([&](auto& s) -> py::object {
      auto& events = const_cast<std::vector<DischargeEvent>&>(s.discharge_events());
      const auto n = static_cast<py::ssize_t>(events.size());
      return view(events, discharge_dtype(), {n}, {static_cast<py::ssize_t>(sizeof(DischargeEvent))});
    });
  }

  std::string repr() const {
    return fmt::format("<hopperdem.Simulation {}D, t = {:.4g}, {}, {} particles inside, {} discharged>", dimension(),
                       time(), phase(), with_simulation([](const auto& s) { return s.particles_inside(); }),
                       with_simulation([](const auto& s) { return s.discharge_events().size(); }));
  }

private:
  PySimulation(RunSession session, std::optional<fs::path> out) : session_(std::move(session)), out_(std::move(out)) {}

  static RunOptions options(const std::optional<fs::path>& out, bool progress, double checkpoint_seconds,
                            double checkpoint_interval, const std::vector<std::string>& overrides) {
    RunOptions o;
    o.write_files = out.has_value();
    if (out) o.output_directory = *out;
    o.progress = progress;
    o.overrides = overrides;
    o.checkpoint = {checkpoint_interval, checkpoint_seconds};
    return o;
  }

  // While one Python thread steps (the GIL released), another must neither step nor look into
  // the arrays the engine is changing.
  void check_not_stepping(const char* what) const {
    if (stepping_)
      throw std::runtime_error(fmt::format("{}: the simulation is stepping in another thread; look at it in a "
                                           "callback or once the stepping call has returned",
                                           what));
  }

  // The steps, the GIL released, back in Python every 50 ms for Ctrl-C and every `every` steps
  // for the callback (which stops the stepping by returning False). The step before Python code
  // runs records all its contacts (`contacts`). True while the run goes on.
  bool drive(const StepLimits& limits, const py::object& callback, std::uint64_t every) {
    if (every == 0) throw py::value_error("every must be at least 1");
    check_not_stepping("step");
    release_views();
    const bool calls_back = !callback.is_none();
    std::uint64_t done = 0;
    while (!finished() && limits.more(done)) {
      bool going = true, call_back = false;
      {
        stepping_ = true;
        const struct Done {
          bool& flag;
          ~Done() { flag = false; }  // the GIL is back by then: a member destroyed after `unlocked`
        } done_stepping{stepping_};
        py::gil_scoped_release unlocked;
        const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(50);
        do {
          const bool record = limits.last(done) || (calls_back && (done + 1) % every == 0);
          going = session_.advance(record);
          ++done;
          call_back = calls_back && done % every == 0;
        } while (going && !call_back && limits.more(done) && std::chrono::steady_clock::now() < until);
        if (!going) final_summary_ = session_.finish();
      }
      if (PyErr_CheckSignals() != 0) stop_on_keyboard_interrupt();
      if (call_back && going) {
        py::object result;
        try {
          result = callback(py::cast(this, py::return_value_policy::reference));
        } catch (py::error_already_set& error) {
          if (!error.matches(PyExc_KeyboardInterrupt)) throw;
          error.restore();  // Ctrl-C during the callback: between two steps, as good a stop
          stop_on_keyboard_interrupt();
        }
        release_views();  // the callback's views, before the engine moves on
        if (result.is(py::bool_(false))) break;
      }
    }
    return !finished();
  }

  // Ctrl-C (the KeyboardInterrupt pending): the run stops at the end of a step, checkpointed
  // where it writes files; the KeyboardInterrupt's note says where and how to go on.
  [[noreturn]] void stop_on_keyboard_interrupt() {
    PyObject *type, *value, *trace;
    PyErr_Fetch(&type, &value, &trace);
    PyErr_NormalizeException(&type, &value, &trace);
    std::string note;
    if (out_) {
      try {
        session_.interrupt();
      } catch (...) {  // a checkpoint that could not be written says so instead
        Py_XDECREF(type);
        Py_XDECREF(value);
        Py_XDECREF(trace);
        throw;
      }
      note = fmt::format("hopperdem: stopped at t = {:.4f}; checkpoint and outputs so far in {}; go on with "
                         "hopperdem.Simulation.resume('{}') or `hopperdem resume {}`",
                         time(), out_->string(), out_->string(), out_->string());
    } else {
      note = fmt::format("hopperdem: stopped at t = {:.4f}, at the end of a step; the simulation is intact: step it "
                         "again, or save it with sim.checkpoint(path)",
                         time());
    }
    if (value && PyObject_HasAttrString(value, "add_note")) {
      PyObject* result = PyObject_CallMethod(value, "add_note", "s", note.c_str());
      Py_XDECREF(result);
    }
    PyErr_Restore(type, value, trace);
    throw py::error_already_set();
  }

  template <class T>
  py::object view(std::vector<T>& field, const py::dtype& dtype, std::vector<py::ssize_t> shape,
                  std::vector<py::ssize_t> strides) {
    return views_.view(py::cast(this, py::return_value_policy::reference), field, dtype, std::move(shape),
                       std::move(strides));
  }
  void release_views() { views_.release(); }

  RunSession session_;
  std::optional<fs::path> out_;
  std::optional<json> final_summary_;
  ViewKeeper views_;  // taken since the last step
  bool stepping_ = false;        // in the steps, the GIL released
};

}  // namespace
}  // namespace hopperdem::python

PYBIND11_MODULE(_core, m) {
  using namespace hopperdem;
  using namespace hopperdem::python;
  m.doc() = "hopperdem: discrete element simulation of the filling and discharge of hoppers (docs/python.md)";
  m.attr("__version__") = HOPPERDEM_VERSION;
  m.attr("__source_dir__") = HOPPERDEM_SOURCE_DIR;  // the checkout this module was built from

  const py::object input_error = py::register_exception<InputError>(m, "InputError", PyExc_ValueError);
  py::register_exception<CheckpointError>(m, "CheckpointError", input_error);
  py::register_exception<SimulationError>(m, "SimulationError", PyExc_RuntimeError);
  py::register_exception<OutputError>(m, "OutputError", PyExc_OSError);

  py::class_<PyScenario>(m, "Scenario", "A scenario: settings checked as `hopperdem check` checks them")
      .def_static("load", &PyScenario::load, py::arg("path"), "Reads a scenario file (TOML)")
      .def_static("from_dict", &PyScenario::from_dict, py::arg("settings"), py::arg("base_directory") = ".",
                  "A scenario from nested dicts ({'hopper': {'orifice': 6}}) or dotted keys ({'hopper.orifice': 6}); "
                  "relative file paths are taken from base_directory")
      .def_static("from_toml", &PyScenario::from_toml, py::arg("text"), py::arg("source") = "Scenario.from_toml",
                  py::arg("base_directory") = ".", "A scenario from TOML text")
      .def(
          "set",
          [](PyScenario& s, const std::string& key, py::handle value) -> PyScenario& {
            s.set(key, value);
            return s;
          },
          py::arg("key"), py::arg("value"), py::return_value_policy::reference_internal,
          "Overrides one setting, as --set does; returns the scenario. InputError (nothing changed) when refused")
      .def(
          "update",
          [](PyScenario& s, const py::dict& values) -> PyScenario& {
            s.update(values);
            return s;
          },
          py::arg("settings"), py::return_value_policy::reference_internal,
          "Overrides several settings at once ({'hopper.diameter': 10, 'hopper.orifice': 5} or nested dicts), "
          "checked together as the command line's --set arguments are; returns the scenario. InputError "
          "(nothing changed) when refused")
      .def("copy", [](const PyScenario& s) { return s; })
      .def("__copy__", [](const PyScenario& s) { return s; })
      .def("__getitem__", &PyScenario::get, py::arg("key"))
      .def_property_readonly("dimension", [](const PyScenario& s) { return s.resolved().settings.dimension; })
      .def_property_readonly("source", [](const PyScenario& s) { return s.resolved().source; })
      .def_property_readonly("overrides", &PyScenario::overrides)
      .def_property_readonly("settings",
                             [](const PyScenario& s) { return to_python(json::parse(io::resolved_as_json(s.resolved()))); },
                             "Every setting resolved, defaults included (run.json's 'settings')")
      .def_property_readonly("toml", [](const PyScenario& s) { return io::resolved_as_toml(s.resolved()); },
                             "Every setting resolved, as TOML (what `hopperdem check` prints)")
      .def_property_readonly("time_step_limit", [](const PyScenario& s) { return s.resolved().time_step_limit; })
      .def("__repr__", [](const PyScenario& s) {
        return fmt::format("<hopperdem.Scenario {} ({}D{})>", s.resolved().source, s.resolved().settings.dimension,
                           s.overrides().empty() ? "" : fmt::format(", {} set", s.overrides().size()));
      });

  py::class_<ParticleArrays>(m, "ParticleArrays",
                             "The particles at one moment, read-only numpy views (one row per particle held)")
      .def_readonly("position", &ParticleArrays::position)
      .def_readonly("velocity", &ParticleArrays::velocity)
      .def_readonly("angular_velocity", &ParticleArrays::angular_velocity)
      .def_readonly("diameter", &ParticleArrays::diameter)
      .def_readonly("mass", &ParticleArrays::mass)
      .def_readonly("id", &ParticleArrays::id)
      .def_readonly("species", &ParticleArrays::species)
      .def_readonly("inserted", &ParticleArrays::inserted)
      .def_readonly("discharged", &ParticleArrays::discharged)
      .def("__len__", [](const ParticleArrays& a) { return a.count; });

  const char* callback_help = "callback(sim) every `every` steps; returning False stops the stepping";
  py::class_<PySimulation>(m, "Simulation", "A run of a scenario, stepped from Python")
      .def(py::init<const PyScenario&, std::optional<fs::path>, bool, double, double>(), py::arg("scenario"),
           py::kw_only(), py::arg("out") = py::none(), py::arg("progress") = false,
           py::arg("checkpoint_seconds") = 600.0, py::arg("checkpoint_interval") = 0.0,
           "out: the folder for the outputs `hopperdem run` writes (None: no files); checkpoints every "
           "checkpoint_seconds of wall clock and checkpoint_interval of simulated time (0: off)")
      .def_static("resume", &PySimulation::resume, py::arg("path"), py::kw_only(), py::arg("out") = py::none(),
                  py::arg("progress") = false, py::arg("checkpoint_seconds") = 600.0,
                  py::arg("checkpoint_interval") = 0.0,
                  "A run from a run folder's checkpoint (it goes on there) or from a checkpoint file (outputs to out)")
      .def("step", &PySimulation::step, py::arg("n") = 1, py::kw_only(), py::arg("callback") = py::none(),
           py::arg("every") = 1, (std::string("n steps; True while the run goes on. ") + callback_help).c_str())
      .def("run_until", &PySimulation::run_until, py::arg("time"), py::kw_only(), py::arg("callback") = py::none(),
           py::arg("every") = 1,
           (std::string("Steps until `time` (to within half a step); True while the run goes on. ") + callback_help)
               .c_str())
      .def("run", &PySimulation::run, py::kw_only(), py::arg("callback") = py::none(), py::arg("every") = 1,
           (std::string("Steps to the end (time.stop, or the hopper empty); returns the summary. ") + callback_help)
               .c_str())
      .def_property_readonly("timeseries", &PySimulation::timeseries,
                             "timeseries.csv's rows so far as a structured array: time, phase, particles_inside, ...")
      .def("summary", &PySimulation::summary, "summary.json's contents as of now ('status': running or finished)")
      .def("checkpoint", &PySimulation::checkpoint, py::arg("path"), "Saves the whole state (Simulation.resume)")
      .def_property_readonly("dimension", &PySimulation::dimension)
      .def_property_readonly("time", &PySimulation::time)
      .def_property_readonly("phase", &PySimulation::phase, "fill, settle, discharge or done")
      .def_property_readonly("step_count", &PySimulation::step_count)
      .def_property_readonly("finished", &PySimulation::finished)
      .def_property_readonly("out", &PySimulation::out)
      .def_property_readonly("settings", &PySimulation::settings)
      .def_property_readonly("particles", &PySimulation::particles)
      .def_property_readonly("contacts", &PySimulation::contacts,
                             "The contacts of the last step before Python code ran, a structured array")
      .def_property_readonly("discharge", &PySimulation::discharge,
                             "Each particle out so far: id, time, mass, inserted, species (discharge.csv)")
      .def("__repr__", &PySimulation::repr);

  bind_engine(m);

  // Shown as hopperdem.X, where they are documented, rather than hopperdem._core.X.
  for (const char* name : {"InputError", "CheckpointError", "SimulationError", "OutputError", "Scenario",
                           "ParticleArrays", "Simulation"})
    m.attr(name).attr("__module__") = "hopperdem";

  m.def(
      "fit_beverloo",
      [](int dimension, const std::vector<double>& orifices, const std::vector<double>& rates, double bulk_density,
         double diameter, double rose_tanaka, double g) {
        const theory::BeverlooFit fit =
            theory::fit_beverloo(dimension, orifices, rates, bulk_density, diameter, rose_tanaka, g);
        py::dict d;
        d["coefficient"] = fit.coefficient;
        d["k"] = fit.k;
        d["r2"] = fit.r2;
        return d;
      },
      py::arg("dimension"), py::arg("orifices"), py::arg("rates"), py::arg("bulk_density"), py::arg("diameter"),
      py::arg("rose_tanaka") = 1.0, py::arg("g") = 1.0,
      "Beverloo's C and k (and R²) from rates over orifices, as `hopperdem sweep` fits them");
  m.def("particle_density", &theory::particle_density, py::arg("dimension"),
        "The particles' material density: mass 1 for diameter 1 (4/pi in 2D, 6/pi in 3D)");
}
