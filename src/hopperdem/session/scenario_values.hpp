#pragma once
// Between reading a scenario (scenario.cpp: TOML, overrides, the registry's checks) and building
// its Settings (build_settings.cpp): the resolved values by key, and the loader's error.
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "hopperdem/session/scenario.hpp"

namespace hopperdem::io {

using SettingValues = std::map<std::string, SettingValue>;

template <class T>
const T& get(const SettingValues& values, const std::string& key) {
  return std::get<T>(values.at(key));
}
// The keys of a [mesh.materials.NAME] table: a wall material's fields (contact.wall_* gives the
// rest), each a number >= 0, or > 0 where `positive`.
struct MaterialKey {
  const char* key;
  double MaterialPair::*field;
  bool positive;
};
inline constexpr MaterialKey kMaterialKeys[] = {
    {"friction", &MaterialPair::friction, false},
    {"displacement_ratio", &MaterialPair::displacement_ratio, true},
    {"normal_damping", &MaterialPair::normal_damping, false},
    {"tangential_damping", &MaterialPair::tangential_damping, false},
    {"tangential_stiffness", &MaterialPair::tangential_stiffness, false},
    {"rolling_friction", &MaterialPair::rolling_friction, false},
    {"rolling_stiffness", &MaterialPair::rolling_stiffness, false},
    {"rolling_damping", &MaterialPair::rolling_damping, false},
    {"surface_energy", &MaterialPair::surface_energy, false},
    {"bridge_volume", &MaterialPair::bridge_volume, false},
    {"surface_tension", &MaterialPair::surface_tension, false},
    {"contact_angle", &MaterialPair::contact_angle, false},
};
const MaterialKey* material_key(const std::string& key);
std::string material_key_list();  // "friction, displacement_ratio, ..."

// The keys of a wall's motion ([box.motions.WALL], [mesh.motions.SURFACE] or a [[mesh.surfaces]]
// entry), for the loader, its messages and docs/settings.md; `of` the motion each belongs to.
struct MotionKey {
  const char* key;
  MotionKind of;  // none: every motion's
  const char* allowed;
  const char* meaning;
};
inline constexpr MotionKey kMotionKeys[] = {
    {"motion", MotionKind::none, "\"none\", \"rotation\", \"translation\" or \"vibration\"", "the wall's motion"},
    {"start", MotionKind::none, "a number >= 0", "time it begins (the wall stands still before); default 0"},
    {"axis", MotionKind::rotation, "three numbers, not all zero (3D only)",
     "the axis' direction (normalised); a 2D wall turns in the plane, counter-clockwise for omega > 0"},
    {"centre", MotionKind::rotation, "[x, y, z] (2D: [x, y])", "a point of the axis; default the origin"},
    {"angular_velocity", MotionKind::rotation, "a number", "omega, rad per time unit, right-handed about axis"},
    {"ramp", MotionKind::rotation, "a number >= 0",
     "omega is reached linearly over this time after start (omega(t) = omega min(1, t / ramp)); default 0"},
    {"velocity", MotionKind::translation, "[x, y, z] (2D: [x, y])", "the wall's constant velocity"},
    {"amplitude", MotionKind::vibration, "a number >= 0", "A: the wall moves by A sin(2 pi f t) along direction"},
    {"frequency", MotionKind::vibration, "a number >= 0", "f, per time unit"},
    {"direction", MotionKind::vibration, "[x, y, z] (2D: [x, y]), not all zero",
     "the direction it vibrates along (normalised); default vertical"},
};
std::string motion_key_list();  // "motion, start, axis, ..."

// Throws InputError "SOURCE: MESSAGE".
[[noreturn]] void fail(const std::string& source, const std::string& message);

// The resolved values as Settings: each plain setting where its registry row says, then what
// is composed from several (the normal law, the sizes, the meshes), with the cross-checks.
Settings build_settings(const SettingValues& values, const std::string& source,
                        const std::filesystem::path& base_directory, const std::vector<MeshSurfaceSpec>& meshes,
                        const std::vector<SurfaceMaterialSpec>& materials, const std::vector<NamedMotion>& box_motions,
                        const std::vector<NamedMotion>& mesh_motions);

// A model's coefficients given while another model (or none) is chosen, which nothing reads:
// warned of, not refused, so that a scenario may switch a model off and on with its keys kept.
std::vector<std::string> unused_model_keys(const Settings& s);

}  // namespace hopperdem::io
