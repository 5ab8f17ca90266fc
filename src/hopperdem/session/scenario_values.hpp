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
// Throws InputError "SOURCE: MESSAGE".
[[noreturn]] void fail(const std::string& source, const std::string& message);

// The resolved values as Settings: each plain setting where its registry row says, then what
// is composed from several (the normal law, the sizes, the meshes), with the cross-checks.
Settings build_settings(const SettingValues& values, const std::string& source,
                        const std::filesystem::path& base_directory, const std::vector<MeshSurfaceSpec>& meshes,
                        const std::vector<SurfaceMaterialSpec>& materials);

}  // namespace hopperdem::io
