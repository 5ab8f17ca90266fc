#pragma once
// Scenario files (TOML): every setting has one entry in a registry holding its key path,
// type, unit, meaning, default (the paper's Table 1, per dimension where they differ), allowed
// values and the Settings field it sets. Loading checks the file against it and produces plain
// Settings.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "hopperdem/session/memory.hpp"
#include "hopperdem/session/run_cost.hpp"
#include "hopperdem/sim/settings.hpp"

namespace hopperdem::io {

using SettingValue = std::variant<std::int64_t, double, bool, std::string, std::vector<double>>;
enum class ValueKind { integer, real, boolean, text, real_list };

struct SettingSpec {
  std::string key;
  ValueKind kind;
  std::string unit;
  std::string meaning;
  SettingValue default_2d, default_3d;
  // numbers: allowed interval; text: allowed choices (empty: any)
  double minimum = -1e300, maximum = 1e300;
  bool minimum_inclusive = true, maximum_inclusive = true;
  std::vector<std::string> choices;
  // Where the value goes in Settings (the registry's `into` and `into_choice`); empty for the
  // settings the loader composes together (the normal law, the size distribution, the meshes).
  std::function<void(Settings&, const SettingValue&)> assign;
  std::string allowed() const;  // "> 0", "in (0, 90]", "one of: a, b"
};

const std::vector<SettingSpec>& setting_registry();

// One [[mesh.surfaces]] entry of a mesh container: an STL file (its path made absolute),
// placed by scale, then rotation (degrees about x, then y, then z), then offset.
struct MeshSurfaceSpec {
  std::string name, file;
  double scale = 1.0;
  std::vector<double> rotation{0, 0, 0}, offset{0, 0, 0};
  bool gate = false;
  WallMotion motion;  // its keys beside the others' (kMotionKeys), axis and direction as given
};

// One [mesh.materials.NAME] table: the wall material of the mesh surface NAME, its keys
// (friction, displacement_ratio, normal_damping, tangential_damping, tangential_stiffness) in
// place of contact.wall_*.
struct SurfaceMaterialSpec {
  std::string surface;
  std::vector<std::pair<std::string, double>> values;  // as written
};

struct Scenario {
  Settings settings;
  std::vector<std::pair<std::string, SettingValue>> resolved;  // every key, in registry order
  std::vector<MeshSurfaceSpec> mesh_surfaces;                  // container.kind = "mesh"
  std::vector<SurfaceMaterialSpec> mesh_materials;             // container.kind = "mesh"
  // [box.motions.WALL] and [mesh.motions.SURFACE] tables, axis and direction as given (a
  // resumed run normalises them as the run did).
  std::vector<NamedMotion> box_motions, mesh_motions;
  std::string source;                                          // file name, for messages
  double time_step_limit = 0;
  std::string time_step_detail;
  MemoryEstimate memory;  // what the run will hold; checked against the machine's memory
  RunCost cost;           // how long it will take at this machine's speed
  bool si_input = false;  // written in SI (units.system = "SI"); `resolved` holds the reduced values
  std::vector<std::string> warnings;  // what is valid but likely a slip (check and run print them; summary.json's "warnings")
};

// Reads, overrides ("key.path=value", value in TOML syntax; bare words are strings) and
// validates. Throws InputError naming file, key path, value and what is allowed; an error in
// override k names it override_names[k] (default "--set 'key.path=value'").
Scenario load_scenario(const std::filesystem::path& file, const std::vector<std::string>& overrides = {});
// A run past a day (RunCost::past_a_day), said with the settings that make it so.
std::string run_cost_warning(const Scenario& scenario);
// The file's text; InputError when it cannot be read.
std::string read_scenario_file(const std::filesystem::path& file);
Scenario parse_scenario(std::string_view text, const std::string& source,
                        const std::vector<std::string>& overrides = {},
                        const std::filesystem::path& base_directory = ".",
                        const std::vector<std::string>& override_names = {});

// The resolved settings as TOML text (for `hopperdem check`) and as JSON text (for run.json).
std::string resolved_as_toml(const Scenario& scenario);
std::string resolved_as_json(const Scenario& scenario);
// A value as TOML source text ("ci", 0.3, [1, 2]).
std::string format_value(const SettingValue& value);
// Markdown reference of every setting, generated from the registry (docs/settings.md).
std::string settings_reference_markdown();

}  // namespace hopperdem::io
