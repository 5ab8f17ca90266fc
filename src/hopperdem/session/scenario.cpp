// Loading a scenario: TOML → checked against the registry → resolved values → Settings.
#include "hopperdem/session/scenario.hpp"
#include "hopperdem/session/units.hpp"
#include "hopperdem/session/run_files.hpp"
#include "hopperdem/session/scenario_table.hpp"
#include "hopperdem/session/scenario_values.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <numbers>
#include <nlohmann/json.hpp>
#include <sstream>
#include <toml++/toml.h>

#include "hopperdem/errors.hpp"
#include "hopperdem/io/stl.hpp"
#include "hopperdem/sim/time_step.hpp"

namespace hopperdem::io {

namespace {

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

std::string closest_key(std::string_view key) {
  std::string best;
  std::size_t best_distance = ~std::size_t{0};
  auto last = [](std::string_view k) { return k.substr(k.rfind('.') + 1); };
  for (const auto& spec : setting_registry()) {
    // A key put in the wrong table should still find its name: weigh the last part too.
    const std::size_t d = std::min(edit_distance(key, spec.key), edit_distance(last(key), last(spec.key)) + 1);
    if (d < best_distance) {
      best_distance = d;
      best = spec.key;
    }
  }
  return best;
}

std::string closest_table(std::string_view table) {
  std::string best;
  std::size_t best_distance = ~std::size_t{0};
  for (const auto& spec : setting_registry()) {
    const std::string prefix = spec.key.substr(0, spec.key.rfind('.'));
    if (const std::size_t d = edit_distance(table, prefix); d < best_distance) {
      best_distance = d;
      best = prefix;
    }
  }
  return best;
}

const SettingSpec* find_spec(std::string_view key) {
  for (const auto& spec : setting_registry())
    if (spec.key == key) return &spec;
  return nullptr;
}

bool is_table_prefix(std::string_view prefix) {
  const std::string with_dot = std::string(prefix) + ".";
  return std::any_of(setting_registry().begin(), setting_registry().end(),
                     [&](const SettingSpec& s) { return s.key.rfind(with_dot, 0) == 0; });
}

std::string describe(const toml::node& node) {
  std::ostringstream out;
  node.visit([&](const auto& value) { out << value; });
  return out.str();
}

std::string where(const std::string& source, const toml::node& node) {
  // An override's value is parsed alone, under the override's name: its line is not the file's.
  if (const auto& path = node.source().path; path && *path != source) return *path;
  const auto& at = node.source().begin;
  return at.line ? fmt::format("{}:{}:{}", source, at.line, at.column) : source;
}

constexpr const char* kMeshSurfaces = "mesh.surfaces";    // an array of tables, outside the registry
constexpr const char* kMeshMaterials = "mesh.materials";  // a table of tables by surface name, likewise
constexpr const char* kBoxMotions = "box.motions";        // tables by wall name, likewise
constexpr const char* kMeshMotions = "mesh.motions";      // tables by surface name, likewise

// Collects every leaf key path of the table, rejecting unknown keys (mesh.surfaces,
// mesh.materials and the motions are collected whole).
void collect(const toml::table& table, const std::string& prefix, const std::string& source,
             std::map<std::string, const toml::node*>& leaves) {
  for (const auto& [name, node] : table) {
    const std::string key = prefix.empty() ? std::string(name.str()) : prefix + "." + std::string(name.str());
    if (find_spec(key) || key == kMeshSurfaces || key == kMeshMaterials || key == kBoxMotions || key == kMeshMotions) {
      leaves[key] = &node;
    } else if (node.is_table() && is_table_prefix(key)) {
      collect(*node.as_table(), key, source, leaves);
    } else if (node.is_table()) {
      throw InputError(fmt::format("{}: unknown table [{}]; did you mean [{}]? (`hopperdem settings` lists them all)",
                                   where(source, node), key, closest_table(key)));
    } else {
      throw InputError(fmt::format("{}: unknown setting '{}'; did you mean '{}'? (`hopperdem settings` lists them all)",
                                   where(source, node), key, closest_key(key)));
    }
  }
}

// `at` names where the value was given: the file's line and column, or the --set argument.
SettingValue convert(const SettingSpec& spec, const toml::node& node, const std::string& at) {
  auto wrong = [&](const std::string& why) {
    return InputError(fmt::format("{}: setting '{}' = {} is not allowed: {} (allowed: {})", at,
                                  spec.key, describe(node), why, spec.allowed()));
  };
  auto check_range = [&](double v) {
    const bool low_ok = spec.minimum_inclusive ? v >= spec.minimum : v > spec.minimum;
    const bool high_ok = spec.maximum_inclusive ? v <= spec.maximum : v < spec.maximum;
    if (!std::isfinite(v) || !low_ok || !high_ok) throw wrong("out of range");
  };
  switch (spec.kind) {
    case ValueKind::integer: {
      std::int64_t v = 0;
      if (auto i = node.value_exact<std::int64_t>()) v = *i;
      else if (auto f = node.value_exact<double>(); f && std::floor(*f) == *f && std::abs(*f) < 9e18)
        v = static_cast<std::int64_t>(*f);
      else throw wrong("expected an integer");
      check_range(static_cast<double>(v));
      return v;
    }
    case ValueKind::real: {
      double v = 0;
      if (auto f = node.value_exact<double>()) v = *f;
      else if (auto i = node.value_exact<std::int64_t>()) v = static_cast<double>(*i);
      else throw wrong("expected a number");
      check_range(v);
      return v;
    }
    case ValueKind::boolean:
      if (auto b = node.value_exact<bool>()) return *b;
      throw wrong("expected true or false");
    case ValueKind::text: {
      auto s = node.value_exact<std::string>();
      if (!s) throw wrong("expected a string");
      if (!spec.choices.empty() && std::find(spec.choices.begin(), spec.choices.end(), *s) == spec.choices.end())
        throw wrong("not a known choice");
      return *s;
    }
    case ValueKind::real_list: {
      const toml::array* array = node.as_array();
      if (!array) throw wrong("expected an array of numbers");
      std::vector<double> values;
      for (const auto& element : *array) {
        auto f = element.value<double>();
        if (!f || !std::isfinite(*f)) throw wrong("expected an array of numbers");
        values.push_back(*f);
      }
      return values;
    }
  }
  throw wrong("unsupported");
}

const MotionKey* motion_key(std::string_view key) {
  for (const MotionKey& known : kMotionKeys)
    if (key == known.key) return &known;
  return nullptr;
}

// "a.b.c=value": the value is read as TOML, and taken as a string if that fails (so
// `--set contact.law=hertz` needs no quotes). Returns the key. A registry key, or a wall
// motion's: "mesh.motions.SURFACE.KEY" or "box.motions.WALL.KEY" (a sweep turns a drum faster),
// which goes into that wall's table, the wall's name taken whole.
// `name` is how errors name the override ("--set 'a.b=v'").
std::string apply_override(toml::table& root, const std::string& assignment, const std::string& name) {
  const auto equals = assignment.find('=');
  if (equals == std::string::npos || equals == 0) throw InputError(fmt::format("{}: expected key.path=value", name));
  const std::string key = assignment.substr(0, equals);
  const std::string value = assignment.substr(equals + 1);
  std::vector<std::string> path;  // the tables down to the value's, then its key
  for (const char* motions : {kBoxMotions, kMeshMotions}) {
    const std::string prefix = std::string(motions) + ".";
    if (key.rfind(prefix, 0) != 0) continue;
    const std::string rest = key.substr(prefix.size());
    const auto dot = rest.rfind('.');
    if (dot == std::string::npos || dot == 0)
      throw InputError(fmt::format("{}: a wall's motion is set as {}NAME.KEY, KEY one of {}", name, prefix,
                                   motion_key_list()));
    const std::string wall = rest.substr(0, dot), leaf = rest.substr(dot + 1);
    if (!motion_key(leaf))
      throw InputError(fmt::format("{}: unknown key '{}' in [{}{}] (allowed: {})", name, leaf, prefix, wall,
                                   motion_key_list()));
    path = {key.substr(0, key.find('.')), "motions", wall, leaf};
  }
  if (path.empty()) {
    if (!find_spec(key))
      throw InputError(fmt::format("{}: unknown setting '{}'; did you mean '{}'?", name, key, closest_key(key)));
    for (std::size_t start = 0, dot = 0; dot != std::string::npos; start = dot + 1) {
      dot = key.find('.', start);
      path.push_back(key.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
    }
  }
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + value, name);
  } catch (const toml::parse_error&) {  // a bare word: the string, still under the override's name
    parsed = toml::parse("v = " + format_value(value), name);
  }
  toml::table* table = &root;
  for (std::size_t k = 0; k + 1 < path.size(); ++k) {
    if (!table->contains(path[k]) || !(*table)[path[k]].is_table()) table->insert_or_assign(path[k], toml::table{});
    table = (*table)[path[k]].as_table();
  }
  table->insert_or_assign(path.back(), std::move(*parsed.get("v")));
  return key;
}

// A wall's motion from the kMotionKeys of `table` (its other keys are the caller's), named
// `label` in messages ("box.motions.floor", "mesh.surfaces[0]"); axis and direction as given.
WallMotion read_motion(const toml::table& table, const std::string& label, const std::string& source, int dimension) {
  WallMotion motion;
  if (dimension == 2) motion.direction = {{0, 1, 0}};  // vertical
  auto wrong = [&](const toml::node& at, const std::string& key, const std::string& why) {
    return InputError(fmt::format("{}: {}.{} = {} is not allowed: {}", where(source, at), label, key, describe(at), why));
  };
  const toml::node* kind = table.get("motion");
  if (kind) {
    const auto text = kind->value_exact<std::string>();
    const auto found = std::find_if(kMotionKindNames.begin(), kMotionKindNames.end(),
                                    [&](const char* name) { return text && *text == name; });
    if (found == kMotionKindNames.end()) throw wrong(*kind, "motion", fmt::format("expected {}", kMotionKeys[0].allowed));
    motion.kind = static_cast<MotionKind>(found - kMotionKindNames.begin());
  }
  for (const auto& entry : table) {
    const toml::node& value = entry.second;  // not a structured binding: clang 14's lambdas cannot capture one
    const std::string key(entry.first.str());
    const MotionKey* known = motion_key(key);
    if (!known || key == "motion") continue;
    if (!kind)
      throw InputError(fmt::format("{}: {}.{} is given without {}.motion ({})", where(source, value), label, key, label,
                                   kMotionKeys[0].allowed));
    if (known->of != MotionKind::none && known->of != motion.kind)
      throw wrong(value, key,
                  fmt::format("it is a {}'s key, and this wall's motion is \"{}\"",
                              kMotionKindNames[static_cast<std::size_t>(known->of)],
                              kMotionKindNames[static_cast<std::size_t>(motion.kind)]));
    const std::string expected = fmt::format("expected {}", known->allowed);
    auto number = [&](bool non_negative) {
      const auto f = value.value<double>();
      if (!f || !std::isfinite(*f) || (non_negative && *f < 0)) throw wrong(value, key, expected);
      return *f;
    };
    auto vector = [&](bool nonzero) {
      const toml::array* array = value.as_array();
      Vec3 x{};
      if (!array || array->size() != static_cast<std::size_t>(dimension)) throw wrong(value, key, expected);
      for (int k = 0; k < dimension; ++k) {
        const auto f = array->get(k)->value<double>();
        if (!f || !std::isfinite(*f)) throw wrong(value, key, expected);
        x[k] = *f;
      }
      if (nonzero && !(norm(x) > 0.0)) throw wrong(value, key, expected);
      return x;
    };
    if (key == "start") motion.start = number(true);
    else if (key == "axis") {
      if (dimension == 2)
        throw wrong(value, key, "a 2D wall turns in the plane: give its sense by the sign of angular_velocity");
      motion.axis = vector(true);
    } else if (key == "centre") motion.centre = vector(false);
    else if (key == "angular_velocity") motion.angular_velocity = number(false);
    else if (key == "ramp") motion.ramp = number(true);
    else if (key == "velocity") motion.velocity = vector(false);
    else if (key == "amplitude") motion.amplitude = number(true);
    else if (key == "frequency") motion.frequency = number(true);
    else if (key == "direction") motion.direction = vector(true);
  }
  return motion;
}

// [box.motions.WALL], [mesh.motions.SURFACE]: each table a wall's motion, by its name.
std::vector<NamedMotion> motion_tables(const toml::node* node, const std::string& label, const std::string& source,
                                       int dimension) {
  std::vector<NamedMotion> motions;
  if (!node) return motions;
  const toml::table* tables = node->as_table();
  if (!tables)
    throw InputError(fmt::format("{}: {} must be tables by wall name: [{}.NAME] with any of {}", where(source, *node),
                                 label, label, motion_key_list()));
  for (const auto& [name, table] : *tables) {
    const std::string wall(name.str()), at = label + "." + wall;
    if (!table.is_table())
      throw InputError(fmt::format("{}: {} must be a table ([{}] with any of {})", where(source, table), at, at,
                                   motion_key_list()));
    for (const auto& [key, value] : *table.as_table())
      if (!motion_key(key.str()))
        throw InputError(fmt::format("{}: unknown key '{}' in [{}] (allowed: {})", where(source, value), key.str(), at,
                                     motion_key_list()));
    motions.push_back({wall, read_motion(*table.as_table(), at, source, dimension)});
  }
  return motions;
}

// A motion's resolved keys: its kind, and for a motion its start and its own keys.
std::vector<std::pair<std::string, SettingValue>> motion_values(const WallMotion& m, int dimension) {
  auto list = [&](const Vec3& x) { return std::vector<double>(x.c.begin(), x.c.begin() + dimension); };
  std::vector<std::pair<std::string, SettingValue>> out{
      {"motion", std::string(kMotionKindNames[static_cast<std::size_t>(m.kind)])}};
  if (m.kind == MotionKind::none) return out;
  out.emplace_back("start", m.start);
  if (m.kind == MotionKind::rotation) {
    if (dimension == 3) out.emplace_back("axis", list(m.axis));
    out.emplace_back("centre", list(m.centre));
    out.emplace_back("angular_velocity", m.angular_velocity);
    out.emplace_back("ramp", m.ramp);
  } else if (m.kind == MotionKind::translation) {
    out.emplace_back("velocity", list(m.velocity));
  } else {
    out.emplace_back("amplitude", m.amplitude);
    out.emplace_back("frequency", m.frequency);
    out.emplace_back("direction", list(m.direction));
  }
  return out;
}

// [[mesh.surfaces]]: each entry's keys checked as the registry's are.
std::vector<MeshSurfaceSpec> mesh_surfaces(const toml::node* node, const std::string& source,
                                           const std::filesystem::path& base_directory) {
  std::vector<MeshSurfaceSpec> surfaces;
  if (!node) return surfaces;
  const toml::array* entries = node->as_array();
  if (!entries || !entries->is_array_of_tables())
    throw InputError(fmt::format("{}: mesh.surfaces must be an array of tables: [[mesh.surfaces]] with file = "
                                 "\"walls.stl\" and optionally name, scale, rotation, offset, gate",
                                 where(source, *node)));
  const std::string allowed = "name, file, scale, rotation, offset, gate, " + motion_key_list();
  for (const auto& entry : *entries) {
    const toml::table& table = *entry.as_table();
    MeshSurfaceSpec surface;
    surface.name = fmt::format("surface_{}", surfaces.size());
    auto wrong = [&](const toml::node& at, const std::string& key, const std::string& why) {
      return InputError(fmt::format("{}: mesh.surfaces[{}].{} = {} is not allowed: {}", where(source, at),
                                    surfaces.size(), key, describe(at), why));
    };
    auto three = [&](const toml::node& at, const std::string& key) {
      std::vector<double> values;
      if (const toml::array* array = at.as_array())
        for (const auto& element : *array)
          if (auto f = element.value<double>(); f && std::isfinite(*f)) values.push_back(*f);
      if (values.size() != 3 || at.as_array()->size() != 3) throw wrong(at, key, "expected three numbers [x, y, z]");
      return values;
    };
    bool has_file = false;
    for (const auto& [name, value] : table) {
      const std::string key(name.str());
      if (key == "name") {
        auto text = value.value_exact<std::string>();
        if (!text || text->empty()) throw wrong(value, key, "expected a non-empty string");
        surface.name = *text;
      } else if (key == "file") {
        auto text = value.value_exact<std::string>();
        if (!text || text->empty()) throw wrong(value, key, "expected the path of an STL file");
        const std::filesystem::path path(*text);
        surface.file = (path.is_absolute() ? path : std::filesystem::absolute(base_directory / path)).string();
        has_file = true;
      } else if (key == "scale") {
        auto f = value.value<double>();
        if (!f || !std::isfinite(*f) || *f <= 0) throw wrong(value, key, "expected a number > 0");
        surface.scale = *f;
      } else if (key == "rotation") {
        surface.rotation = three(value, key);
      } else if (key == "offset") {
        surface.offset = three(value, key);
      } else if (key == "gate") {
        auto b = value.value_exact<bool>();
        if (!b) throw wrong(value, key, "expected true or false");
        surface.gate = *b;
      } else if (!motion_key(key)) {
        throw InputError(fmt::format("{}: unknown key '{}' in [[mesh.surfaces]] (allowed: {})", where(source, value),
                                     key, allowed));
      }
    }
    surface.motion = read_motion(table, fmt::format("mesh.surfaces[{}]", surfaces.size()), source, 3);
    if (!has_file) throw InputError(fmt::format("{}: a [[mesh.surfaces]] entry without file = \"...\" (its STL file)",
                                                where(source, entry)));
    surfaces.push_back(std::move(surface));
  }
  return surfaces;
}

// [mesh.materials.NAME]: each table's keys those of a wall material, each value a number >= 0
// (displacement_ratio > 0).
std::vector<SurfaceMaterialSpec> mesh_materials(const toml::node* node, const std::string& source) {
  std::vector<SurfaceMaterialSpec> materials;
  if (!node) return materials;
  const std::string allowed = material_key_list();
  const toml::table* tables = node->as_table();
  if (!tables)
    throw InputError(fmt::format("{}: mesh.materials must be tables by surface name: [mesh.materials.walls] with "
                                 "any of {}",
                                 where(source, *node), allowed));
  for (const auto& [name, table] : *tables) {
    SurfaceMaterialSpec material{std::string(name.str()), {}};
    if (!table.is_table())
      throw InputError(fmt::format("{}: mesh.materials.{} must be a table ([mesh.materials.{}] with any of {})",
                                   where(source, table), material.surface, material.surface, allowed));
    for (const auto& [key_name, value] : *table.as_table()) {
      const std::string key(key_name.str());
      const MaterialKey* known = material_key(key);
      if (!known)
        throw InputError(fmt::format("{}: unknown key '{}' in [mesh.materials.{}] (allowed: {})", where(source, value),
                                     key, material.surface, allowed));
      const auto f = value.value<double>();
      const bool positive = known->positive;
      if (!f || !std::isfinite(*f) || *f < 0 || (positive && *f == 0))
        throw InputError(fmt::format("{}: mesh.materials.{}.{} = {} is not allowed: expected a number {}",
                                     where(source, value), material.surface, key, describe(value),
                                     positive ? "> 0" : ">= 0"));
      material.values.emplace_back(key, *f);
    }
    materials.push_back(std::move(material));
  }
  return materials;
}

void insert_values(toml::table& table, const std::vector<std::pair<std::string, SettingValue>>& values) {
  for (const auto& entry : values) {  // not a structured binding: clang 14's lambdas cannot capture one
    const std::string& key = entry.first;
    std::visit(
        [&](const auto& x) {
          if constexpr (std::is_same_v<std::decay_t<decltype(x)>, std::vector<double>>) {
            toml::array array;
            for (double e : x) array.push_back(e);
            table.insert(key, std::move(array));
          } else {
            table.insert(key, x);
          }
        },
        entry.second);
  }
}

toml::table as_toml(const Scenario& scenario) {
  toml::table root;
  for (const auto& [key, value] : scenario.resolved) {
    toml::table* table = &root;
    std::size_t start = 0;
    for (auto dot = key.find('.'); dot != std::string::npos; start = dot + 1, dot = key.find('.', start)) {
      const std::string part = key.substr(start, dot - start);
      if (!table->contains(part)) table->insert(part, toml::table{});
      table = (*table)[part].as_table();
    }
    const std::string leaf = key.substr(start);
    std::visit(
        [&](const auto& x) {
          using T = std::decay_t<decltype(x)>;
          if constexpr (std::is_same_v<T, std::vector<double>>) {
            toml::array array;
            for (double e : x) array.push_back(e);
            table->insert(leaf, std::move(array));
          } else {
            table->insert(leaf, x);
          }
        },
        value);
  }
  if (!scenario.mesh_surfaces.empty()) {
    toml::array surfaces;
    for (const MeshSurfaceSpec& m : scenario.mesh_surfaces) {
      toml::array rotation, offset;
      for (int k = 0; k < 3; ++k) rotation.push_back(m.rotation[k]), offset.push_back(m.offset[k]);
      toml::table surface{{"name", m.name},         {"file", m.file},     {"scale", m.scale},
                          {"rotation", std::move(rotation)}, {"offset", std::move(offset)}, {"gate", m.gate}};
      if (m.motion.kind != MotionKind::none) insert_values(surface, motion_values(m.motion, 3));
      surfaces.push_back(std::move(surface));
    }
    if (!root.contains("mesh")) root.insert("mesh", toml::table{});
    root["mesh"].as_table()->insert("surfaces", std::move(surfaces));
  }
  if (!scenario.mesh_materials.empty()) {
    toml::table materials;
    for (const SurfaceMaterialSpec& m : scenario.mesh_materials) {
      toml::table values;
      for (const auto& [key, value] : m.values) values.insert(key, value);
      materials.insert(m.surface, std::move(values));
    }
    if (!root.contains("mesh")) root.insert("mesh", toml::table{});
    root["mesh"].as_table()->insert("materials", std::move(materials));
  }
  for (const auto& [table, motions] : {std::pair{"box", &scenario.box_motions}, std::pair{"mesh", &scenario.mesh_motions}}) {
    if (motions->empty()) continue;
    toml::table by_wall;
    for (const NamedMotion& m : *motions) {
      toml::table values;
      insert_values(values, motion_values(m.motion, scenario.settings.dimension));
      by_wall.insert(m.wall, std::move(values));
    }
    if (!root.contains(table)) root.insert(table, toml::table{});
    root[table].as_table()->insert("motions", std::move(by_wall));
  }
  return root;
}

}  // namespace

void fail(const std::string& source, const std::string& message) {
  throw InputError(fmt::format("{}: {}", source, message));
}

const MaterialKey* material_key(const std::string& key) {
  for (const MaterialKey& known : kMaterialKeys)
    if (key == known.key) return &known;
  return nullptr;
}
std::string motion_key_list() {
  std::vector<std::string> keys;
  for (const MotionKey& known : kMotionKeys) keys.emplace_back(known.key);
  return fmt::format("{}", fmt::join(keys, ", "));
}
std::string material_key_list() {
  std::vector<std::string> keys;
  for (const MaterialKey& known : kMaterialKeys) keys.emplace_back(known.key);
  return fmt::format("{}", fmt::join(keys, ", "));
}

Scenario parse_scenario(std::string_view text, const std::string& source, const std::vector<std::string>& overrides,
                        const std::filesystem::path& base_directory, const std::vector<std::string>& override_names) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("{}:{}:{}: not valid TOML: {}", source, e.source().begin.line,
                                 e.source().begin.column, e.description()));
  }
  return scenario_from_table(std::move(root), source, overrides, base_directory, override_names);
}

namespace {

// A scenario written in SI (units.system = "SI"): every number given with a unit, divided by
// that unit's SI size (units.diameter, units.density, units.gravity), becomes the reduced value
// the engine runs on; the resolved scenario says "reduced" (a resumed run reads it as is) and
// keeps the scales, which put the outputs back into SI.
void to_reduced_units(std::map<std::string, SettingValue>& values,
                      const std::map<std::string, const toml::node*>& leaves, int dimension, const std::string& source) {
  if (dimension != 3)
    fail(source, "units.system = \"SI\" is for spheres (simulation.dimension = 3): a disc's mass has no SI "
                 "measure without a thickness");
  PhysicalUnits u;
  u.diameter = std::get<double>(values.at("units.diameter"));
  u.density = std::get<double>(values.at("units.density"));
  u.gravity = std::get<double>(values.at("units.gravity"));
  if (!(u.diameter > 0) || !(u.density > 0))
    fail(source, fmt::format("units.system = \"SI\" needs units.diameter (sigma in m, the largest diameter; here "
                             "{}) and units.density (kg/m^3; here {})",
                             u.diameter, u.density));
  for (const auto& spec : setting_registry()) {
    const auto unit = si_unit(spec.unit, u);
    if (!unit || !leaves.contains(spec.key)) continue;  // defaults are reduced already
    SettingValue& value = values.at(spec.key);
    if (auto* x = std::get_if<double>(&value)) *x /= unit->per_reduced;
    else if (auto* list = std::get_if<std::vector<double>>(&value))
      for (double& v : *list) v /= unit->per_reduced;
  }
  values["units.system"] = std::string("reduced");
}

}  // namespace

Scenario scenario_from_table(toml::table root, const std::string& source, const std::vector<std::string>& overrides,
                             const std::filesystem::path& base_directory,
                             const std::vector<std::string>& override_names) {
  std::map<std::string, std::string> set_by;  // a key given by an override: how errors name it
  for (std::size_t k = 0; k < overrides.size(); ++k) {
    const std::string name =
        k < override_names.size() ? override_names[k] : fmt::format("--set '{}'", overrides[k]);
    set_by[apply_override(root, overrides[k], name)] = name;
  }
  auto at = [&](const std::string& key, const toml::node& node) {
    const auto set = set_by.find(key);
    return set != set_by.end() ? set->second : where(source, node);
  };

  std::map<std::string, const toml::node*> leaves;
  collect(root, "", source, leaves);
  // The dimension picks the defaults of everything else, so it is read first.
  int dimension = 3;
  if (auto it = leaves.find("simulation.dimension"); it != leaves.end())
    dimension = static_cast<int>(std::get<std::int64_t>(convert(*find_spec(it->first), *it->second, at(it->first, *it->second))));

  const auto surfaces = leaves.find(kMeshSurfaces);
  Scenario scenario;
  if (surfaces != leaves.end()) {
    scenario.mesh_surfaces = mesh_surfaces(surfaces->second, source, base_directory);
    leaves.erase(surfaces);
  }
  if (const auto materials = leaves.find(kMeshMaterials); materials != leaves.end()) {
    scenario.mesh_materials = mesh_materials(materials->second, source);
    leaves.erase(materials);
  }
  for (const auto& [key, motions] : {std::pair{kBoxMotions, &scenario.box_motions}, std::pair{kMeshMotions, &scenario.mesh_motions}})
    if (const auto found = leaves.find(key); found != leaves.end()) {
      *motions = motion_tables(found->second, key, source, dimension);
      leaves.erase(found);
    }

  scenario.source = source;
  std::map<std::string, SettingValue> values;
  for (const auto& spec : setting_registry()) {
    auto it = leaves.find(spec.key);
    values[spec.key] = it != leaves.end() ? convert(spec, *it->second, at(spec.key, *it->second))
                                          : (dimension == 2 ? spec.default_2d : spec.default_3d);
  }
  scenario.si_input = std::get<std::string>(values.at("units.system")) == "SI";
  if (scenario.si_input) to_reduced_units(values, leaves, dimension, source);
  for (const auto& spec : setting_registry()) scenario.resolved.emplace_back(spec.key, values.at(spec.key));
  scenario.settings = build_settings(values, source, base_directory, scenario.mesh_surfaces, scenario.mesh_materials,
                                     scenario.box_motions, scenario.mesh_motions);
  for (std::string& unused : unused_model_keys(scenario.settings)) scenario.warnings.push_back(source + ": " + unused);

  scenario.time_step_limit = time_step_limit(scenario.settings, &scenario.time_step_detail);
  if (scenario.settings.step > scenario.time_step_limit)
    fail(source, fmt::format("time.step = {} is too large for the stiffest contact this run can reach; allowed: "
                             "time.step <= {:.4g} ({})",
                             scenario.settings.step, scenario.time_step_limit, scenario.time_step_detail));
  scenario.memory = estimate_memory(scenario.settings);
  if (const double machine = machine_memory(); machine > 0 && scenario.memory.total() > machine)
    fail(source, fmt::format("this run needs about {} of memory, more than this machine's {}: reduce "
                             "particles.count = {} (or run it on a larger machine)",
                             scenario.memory.describe(), format_bytes(machine), scenario.settings.count));
  scenario.cost = estimate_run_cost(scenario.settings);
  return scenario;
}

std::string run_cost_warning(const Scenario& scenario) {
  const Settings& s = scenario.settings;
  return fmt::format("{}: this run would take about {} on this machine ({:.3g} steps of time.step = {} to "
                     "time.stop = {}, for particles.count = {}); is that what you meant?",
                     scenario.source, format_duration(scenario.cost.seconds), scenario.cost.steps, s.step, s.stop,
                     s.count);
}

std::string read_scenario_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in || std::filesystem::is_directory(file))
    throw InputError(fmt::format("cannot read scenario file '{}': {}", file.string(),
                                 std::filesystem::exists(file) ? "not a readable file" : "no such file"));
  std::ostringstream contents;
  contents << in.rdbuf();
  return contents.str();
}

Scenario load_scenario(const std::filesystem::path& file, const std::vector<std::string>& overrides) {
  return parse_scenario(read_scenario_file(file), file.string(), overrides, file.parent_path());
}

// Written by hand rather than by toml++, whose doubles carry every digit (0.29999999999999999).
std::string resolved_as_toml(const Scenario& scenario) {
  std::string out, table;
  for (const auto& [key, value] : scenario.resolved) {
    const std::string prefix = key.substr(0, key.rfind('.'));
    if (prefix != table) {
      out += fmt::format("{}[{}]\n", out.empty() ? "" : "\n", prefix);
      table = prefix;
    }
    out += fmt::format("{} = {}\n", key.substr(key.rfind('.') + 1), format_value(value));
  }
  auto lines = [&](const std::vector<std::pair<std::string, SettingValue>>& values) {
    for (const auto& [key, value] : values) out += fmt::format("{} = {}\n", key, format_value(value));
  };
  for (const MeshSurfaceSpec& m : scenario.mesh_surfaces) {
    out += fmt::format("\n[[mesh.surfaces]]\nname = {}\nfile = {}\nscale = {}\nrotation = {}\noffset = {}\ngate = {}\n",
                       format_value(m.name), format_value(m.file), format_value(m.scale), format_value(m.rotation),
                       format_value(m.offset), format_value(m.gate));
    if (m.motion.kind != MotionKind::none) lines(motion_values(m.motion, 3));
  }
  for (const SurfaceMaterialSpec& m : scenario.mesh_materials) {
    out += fmt::format("\n[mesh.materials.{}]\n", format_value(m.surface));
    for (const auto& [key, value] : m.values) out += fmt::format("{} = {}\n", key, format_value(value));
  }
  for (const auto& [table, motions] : {std::pair{"box", &scenario.box_motions}, std::pair{"mesh", &scenario.mesh_motions}})
    for (const NamedMotion& m : *motions) {
      out += fmt::format("\n[{}.motions.{}]\n", table, format_value(m.wall));
      lines(motion_values(m.motion, scenario.settings.dimension));
    }
  return out;
}

std::string resolved_as_json(const Scenario& scenario) {
  std::ostringstream out;
  out << toml::json_formatter{as_toml(scenario)};
  return out.str();
}

std::string format_value(const SettingValue& value) {
  return std::visit(
      [](const auto& x) -> std::string {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, std::string>) {
          std::ostringstream quoted;
          quoted << toml::value<std::string>(x);  // TOML's own escaping
          return quoted.str();
        } else if constexpr (std::is_same_v<T, bool>) {
          return x ? "true" : "false";
        } else if constexpr (std::is_same_v<T, std::vector<double>>) {
          return fmt::format("[{}]", fmt::join(x, ", "));
        } else {
          return fmt::format("{}", x);
        }
      },
      value);
}

namespace {

std::string motions_reference_markdown() {
  std::string out = R"(
## Moving walls

A mesh surface (its `[[mesh.surfaces]]` table, or `[mesh.motions.NAME]` for any surface by name:
a built-in shape's, e.g. the drum's "drum" and "ends") and a box's wall (`[box.motions.NAME]`:
"floor", "wall_x_low", "wall_x_high", "wall_y_low", "wall_y_high"; 2D "floor", "wall_left",
"wall_right") may move: a rotation about an axis, a translation or a vibration. Its position at
time t is worked out from its start and t (a resumed run places it with the same bits); the
wall's velocity at the contact point enters every contact with it. A gate, and the analytic
hopper's walls, do not move. One key of a wall's table is set from the command line as
`--set mesh.motions.drum.angular_velocity=0.2` (`box.motions.WALL.KEY` likewise), and varied in a
sweep as `--vary mesh.motions.drum.angular_velocity=0.05,0.1,0.2`.

| key | allowed | meaning |
|---|---|---|
)";
  for (const MotionKey& key : kMotionKeys)
    out += fmt::format("| `{}` | {}{} | {} |\n", key.key, key.allowed,
                       key.of == MotionKind::none ? "" : fmt::format(" ({})", kMotionKindNames[static_cast<std::size_t>(key.of)]),
                       key.meaning);
  return out + R"(
```toml
[mesh.motions.drum]      # mesh.shape = "drum": turn it about its axis
motion = "rotation"
axis = [0, 1, 0]
centre = [0, 0, 10]      # its axis: at height hopper.diameter / 2
angular_velocity = 0.5   # rad per time unit, reached over the ramp
ramp = 2.0
start = 5.0

[box.motions.floor]      # a vibrating floor
motion = "vibration"
amplitude = 0.1
frequency = 2.0
direction = [0, 0, 1]
```
)";
}

}  // namespace

std::string settings_reference_markdown() {
  std::string out =
      "# Scenario settings\n\nGenerated by `hopperdem settings` from the registry in "
      "`src/hopperdem/session/settings.cpp`. Units are the reduced units of SPEC §1 (σ, m, g). Where 2D and 3D "
      "defaults differ both are given (2D / 3D); defaults follow the paper's Table 1.\n\n"
      "| key | unit | default | allowed | meaning |\n|---|---|---|---|---|\n";
  for (const auto& spec : setting_registry()) {
    const std::string d2 = format_value(spec.default_2d), d3 = format_value(spec.default_3d);
    out += fmt::format("| `{}` | {} | {} | {} | {} |\n", spec.key, spec.unit, d2 == d3 ? d2 : d2 + " / " + d3,
                       spec.allowed(), spec.meaning);
  }
  return out + R"(
## Mesh surfaces

`container.kind = "mesh"` takes its walls from a built-in `mesh.shape` (cone, pyramid, wedge,
insert, eccentric: made from the `hopper.*` measures) and/or from STL files, one
`[[mesh.surfaces]]` table each (ASCII or binary, read by assimp; relative paths from the
scenario's folder). `hopperdem shape SCENARIO --out DIR` writes any of them as STL files to
open or edit. The outlet plane is z = 0, and filling (gradual, lattice or a file) places
particles inside the walls: where a horizontal ray crosses them an odd number of times.

```toml
[[mesh.surfaces]]
name = "hopper"          # in messages and outputs (default surface_0, surface_1, ...)
file = "hopper.stl"
scale = 1.0              # coordinates times this (e.g. 1/d for a drawing in millimetres)
rotation = [0, 0, 0]     # degrees about x, then y, then z, after scaling
offset = [0, 0, 0]       # added last; the outlet plane is z = 0
gate = false             # removed at time.open (at most one surface, the built-in shape's included)
```

Each surface, built-in or from a file, may have its own wall material: a `[mesh.materials.NAME]`
table with any of )" + material_key_list() + R"(; the keys it leaves out come from `contact.wall_*`.

```toml
[mesh.materials.ends]    # a plane-flow wedge's end walls, of glass
friction = 0.1
```
)" + motions_reference_markdown();
}

}  // namespace hopperdem::io
