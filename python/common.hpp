#pragma once
// What the Python module's classes share: Python values as settings, the scenario, numpy
// views into the engine's arrays kept valid while it moves, structured dtypes.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include <cstddef>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "hopperdem/errors.hpp"
#include "hopperdem/session/scenario.hpp"
#include "hopperdem/session/scenario_table.hpp"
#include "hopperdem/sim/engine.hpp"

namespace hopperdem::python {

namespace py = pybind11;
namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

inline py::object to_python(const json& value) { return py::module_::import("json").attr("loads")(value.dump()); }

inline std::string type_name(py::handle value) { return py::str(py::type::of(value).attr("__name__")); }

// A Python value as a TOML value, held as {v = value}; numbers of numpy count as numbers.
// `path` names the setting in errors.
inline toml::table to_toml(py::handle value, const std::string& path, const std::string& source);

// A dict's key as a setting's name, refused unless a string.
inline std::string key_text(py::handle key, const std::string& prefix, const std::string& source) {
  if (!py::isinstance<py::str>(key))
    throw InputError(fmt::format("{}: key {} under '{}' is a {}, not a string", source, std::string(py::repr(key)),
                                 prefix, type_name(key)));
  return key.cast<std::string>();
}

inline void fill_table(toml::table& table, const py::dict& values, const std::string& prefix, const std::string& source) {
  for (const auto& [key_object, value] : values) {
    const std::string key = key_text(key_object, prefix, source);
    // "hopper.orifice": 6 is hopper = {orifice = 6}
    toml::table* target = &table;
    std::string leaf = key;
    for (auto dot = leaf.find('.'); dot != std::string::npos; dot = leaf.find('.')) {
      const std::string part = leaf.substr(0, dot);
      if (!target->contains(part) || !(*target)[part].is_table()) target->insert_or_assign(part, toml::table{});
      target = (*target)[part].as_table();
      leaf = leaf.substr(dot + 1);
    }
    const std::string path = prefix.empty() ? key : prefix + "." + key;
    if (py::isinstance<py::dict>(value) && target->contains(leaf) && (*target)[leaf].is_table()) {
      fill_table(*(*target)[leaf].as_table(), value.cast<py::dict>(), path, source);
      continue;
    }
    toml::table held = to_toml(value, path, source);
    target->insert_or_assign(leaf, std::move(*held.get("v")));
  }
}

inline toml::table to_toml(py::handle value, const std::string& path, const std::string& source) {
  const py::module_ numpy = py::module_::import("numpy");
  const py::object object = py::reinterpret_borrow<py::object>(value);
  toml::table held;
  if (py::isinstance<py::str>(value)) {
    held.insert("v", value.cast<std::string>());
  } else if (py::isinstance<py::dict>(value)) {
    toml::table table;
    fill_table(table, value.cast<py::dict>(), path, source);
    held.insert("v", std::move(table));
  } else if (py::isinstance<py::bool_>(value) || py::isinstance(value, numpy.attr("bool_"))) {
    held.insert("v", py::bool_(object).cast<bool>());
  } else if (py::isinstance<py::list>(value) || py::isinstance<py::tuple>(value) || py::isinstance<py::array>(value)) {
    toml::array array;
    for (py::handle item : py::iter(value)) {
      toml::table element = to_toml(item, path, source);
      array.push_back(std::move(*element.get("v")));
    }
    held.insert("v", std::move(array));
  } else if (py::isinstance<py::int_>(value) || py::isinstance(value, numpy.attr("integer"))) {
    held.insert("v", py::int_(object).cast<std::int64_t>());
  } else if (py::isinstance<py::float_>(value) || py::isinstance(value, numpy.attr("floating"))) {
    held.insert("v", py::float_(object).cast<double>());
  } else {
    throw InputError(fmt::format("{}: setting '{}' = {} is not allowed: a {} is no setting's value (allowed: a "
                                 "number, True or False, a string, a list of numbers, a dict)",
                                 source, path, std::string(py::repr(value)), type_name(value)));
  }
  return held;
}

// A Python value as TOML source text ("6", "'hertz'", "[1.0, 2.0]").
inline std::string toml_text(py::handle value, const std::string& key, const std::string& source) {
  std::ostringstream out;
  out << toml::toml_formatter{to_toml(value, key, source)};
  const std::string text = out.str();
  return text.substr(text.find('=') + 2);
}

// A scenario as the command line reads it, from a file or a dictionary, with the overrides
// of `set` on top; re-checked whole at every `set`.
class PyScenario {
public:
  static PyScenario load(const fs::path& file) {
    PyScenario s(file.string(), file.parent_path());
    s.text_ = io::read_scenario_file(file);
    s.resolve();
    return s;
  }
  static PyScenario from_dict(const py::dict& values, const fs::path& base_directory) {
    PyScenario s("Scenario.from_dict", base_directory);
    fill_table(s.table_, values, "", s.source_);
    s.resolve();
    return s;
  }
  static PyScenario from_toml(const std::string& text, const std::string& source, const fs::path& base_directory) {
    PyScenario s(source, base_directory);
    s.text_ = text;
    s.resolve();
    return s;
  }

  // Nothing changes when the new value is refused.
  void set(const std::string& key, py::handle value) {
    const std::string name = fmt::format("Scenario.set('{}', {})", key, std::string(py::repr(value)));
    overrides_.push_back(key + "=" + toml_text(value, key, name));
    names_.push_back(name);
    try {
      resolve_blaming(names_.size() - 1);
    } catch (...) {
      overrides_.pop_back();
      names_.pop_back();
      throw;
    }
  }

  // Several settings at once ({'hopper.diameter': 10, 'hopper.orifice': 5}, or nested dicts),
  // checked together as the command line's --set arguments are, so their order does not
  // matter; nothing changes when the change is refused.
  void update(const py::dict& values) {
    const std::size_t before = overrides_.size();
    try {
      add_overrides(values, "");
      resolve_blaming(before);
    } catch (...) {
      overrides_.resize(before);
      names_.resize(before);
      throw;
    }
  }

  const io::Scenario& resolved() const { return resolved_; }
  const std::vector<std::string>& overrides() const { return overrides_; }

  py::object get(const std::string& key) const {
    for (const auto& [k, value] : resolved_.resolved)
      if (k == key) return std::visit([](const auto& v) -> py::object { return py::cast(v); }, value);
    throw py::key_error(fmt::format("no setting '{}' (hopperdem settings lists them all)", key));
  }

private:
  PyScenario(std::string source, fs::path base) : source_(std::move(source)), base_(std::move(base)) {}
  void add_overrides(const py::dict& values, const std::string& prefix) {
    for (const auto& [k, value] : values) {
      const std::string name = key_text(k, prefix, "Scenario.update");
      const std::string key = prefix.empty() ? name : prefix + "." + name;
      if (py::isinstance<py::dict>(value)) {
        add_overrides(value.cast<py::dict>(), key);
        continue;
      }
      const std::string call = fmt::format("Scenario.update({{'{}': {}}})", key, std::string(py::repr(value)));
      overrides_.push_back(key + "=" + toml_text(value, key, call));
      names_.push_back(call);
    }
  }
  void resolve() {
    resolved_ = text_ ? io::parse_scenario(*text_, source_, overrides_, base_, names_)
                      : io::scenario_from_table(table_, source_, overrides_, base_, names_);
  }
  // Resolves with the changes from names_[first] on; a cross-check they fail (an orifice wider
  // than the hopper) is named by those changes, not by the scenario's file, which is as it was.
  void resolve_blaming(std::size_t first) {
    try {
      resolve();
    } catch (const InputError& e) {
      const std::string message = e.what();
      for (std::size_t k = first; k < names_.size(); ++k)
        if (message.find(names_[k]) != std::string::npos) throw;  // it names its change already
      std::vector<std::string> changes(names_.begin() + static_cast<std::ptrdiff_t>(first), names_.end());
      const std::string prefix = source_ + ": ";
      throw InputError(fmt::format("{} refused: {} (the scenario: {})", fmt::join(changes, ", "),
                                   message.starts_with(prefix) ? message.substr(prefix.size()) : message, source_));
    }
  }

  std::string source_;
  fs::path base_;
  std::optional<std::string> text_;  // a file's or a string's text; else table_
  toml::table table_;
  std::vector<std::string> overrides_, names_;
  io::Scenario resolved_;
};

inline py::dtype structured(const std::vector<std::tuple<const char*, std::string, std::size_t>>& fields, std::size_t size) {
  py::list names, formats, offsets;
  for (const auto& [name, format, offset] : fields) {
    names.append(name);
    formats.append(format);
    offsets.append(offset);
  }
  py::dict spec;
  spec["names"] = names;
  spec["formats"] = formats;
  spec["offsets"] = offsets;
  spec["itemsize"] = size;
  return py::dtype::from_args(spec);
}

template <int D>
py::dtype contact_dtype() {
  using R = ContactRecord<D>;
  const std::string vec = fmt::format("({},)f8", D);
  return structured({{"wall", "?", offsetof(R, wall)},
                     {"a", "u8", offsetof(R, a)},
                     {"b", "u8", offsetof(R, b)},
                     {"point", vec, offsetof(R, point)},
                     {"normal", vec, offsetof(R, normal)},
                     {"force", vec, offsetof(R, force_on_a)},
                     {"normal_force", "f8", offsetof(R, elastic_normal)},
                     {"tangential_force", vec, offsetof(R, tangential)},
                     {"tangential_displacement", vec, offsetof(R, displacement)},
                     {"displacement_limit", "f8", offsetof(R, displacement_limit)}},
                    sizeof(R));
}


// Numpy views into an engine's arrays. A view shows the state at the moment it was taken:
// before the engine next moves (release), each live view is handed the buffer it looks into
// and the engine goes on with a copy, so a view never shows memory the engine has freed.
class ViewKeeper {
public:
  // A read-only view of `field`, keeping `owner` (the Python object holding the engine) alive.
  template <class T>
  py::object view(py::object owner, std::vector<T>& field, const py::dtype& dtype, std::vector<py::ssize_t> shape,
                  std::vector<py::ssize_t> strides) {
    auto guard = std::make_shared<Guard>();
    guard->owner = std::move(owner);
    views_.push_back({guard, &field, [&field] {
                        auto kept = std::make_shared<std::vector<T>>(std::move(field));
                        field = *kept;
                        return std::shared_ptr<const void>(kept);
                      }});
    py::capsule base(new std::shared_ptr<Guard>(guard), [](void* p) { delete static_cast<std::shared_ptr<Guard>*>(p); });
    py::array array(dtype, std::move(shape), std::move(strides), field.empty() ? nullptr : field.data(), base);
    array.attr("setflags")(py::arg("write") = false);
    return array;
  }

  // Hands each live view the buffer it shows (one copy per array looked at): before a step.
  void release() {
    std::map<const void*, std::shared_ptr<const void>> kept;
    for (LiveView& v : views_)
      if (const auto guard = v.guard.lock()) {
        auto& buffer = kept[v.field];
        if (!buffer) buffer = v.detach();
        guard->kept = buffer;
        guard->owner = py::none();
      }
    views_.clear();
  }

private:
  // What a view looks into: the engine's array while it is the engine's, then `kept`.
  struct Guard {
    std::shared_ptr<const void> kept;
    py::object owner;
  };
  struct LiveView {
    std::weak_ptr<Guard> guard;
    const void* field;
    std::function<std::shared_ptr<const void>()> detach;
  };
  std::vector<LiveView> views_;  // taken since the last release
};

// Under mpirun every process would run the whole scenario into the same files: refused.
template <class T>
T&& in_one_process(T&& value) {
  for (const char* variable : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"})
    if (const char* size = std::getenv(variable); size && std::atoi(size) > 1)
      throw InputError(fmt::format("the Python module runs as one process, and this is one of {} under mpirun: "
                                   "run the scenario over MPI ranks with `mpirun hopperdem run SCENARIO`",
                                   size));
  return std::forward<T>(value);
}

// hopperdem.Engine (engine.cpp).
void bind_engine(py::module_& m);

}  // namespace hopperdem::python
