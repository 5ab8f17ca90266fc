// hopperdem shape SCENARIO [--out DIR]: the scenario's walls as STL files, and the scenario
// lines that use them.
#include <fmt/format.h>

#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "command.hpp"
#include "hopperdem/io/atomic_file.hpp"
#include "hopperdem/errors.hpp"
#include "hopperdem/session/scenario.hpp"
#include "hopperdem/io/stl.hpp"

namespace hopperdem::app {

namespace {

// A mesh container's surfaces, or a 3D hopper's as a cone of mesh.segments corners.
std::vector<MeshSurface> wall_surfaces(const Settings& s, const std::string& scenario_file) {
  if (s.dimension == 3 && s.container == ContainerKind::hopper) {
    MeshShape cone = s.mesh_shape;
    cone.kind = BuiltinShape::cone;
    return builtin_mesh(s.hopper, cone);
  }
  if (s.container != ContainerKind::mesh)
    throw InputError(
        fmt::format("{}: 'hopperdem shape' writes a mesh container or a 3D hopper "
                    "(container.kind = \"mesh\" or \"hopper\" with "
                    "simulation.dimension = 3)",
                    scenario_file));
  return s.mesh_surfaces;
}

}  // namespace

Command declare_shape(CLI::App& app) {
  struct Options {
    std::string scenario;
    std::vector<std::string> overrides;
    std::string output_directory = "mesh";
  };
  auto given = std::make_shared<Options>();
  CLI::App* shape = app.add_subcommand(
      "shape",
      "write the scenario's walls as STL files, one per surface (a mesh container's, or a 3D hopper's as "
      "a mesh.shape = \"cone\" of mesh.segments corners)");
  shape->add_option("scenario", given->scenario, "scenario file (TOML)")->required();
  shape->add_option("--set", given->overrides, "override a setting: key.path=value (repeatable)");
  shape->add_option("--out,-o", given->output_directory, "output folder")->capture_default_str();
  auto shape_it = [given](const Context&) {
    const io::Scenario scenario = io::load_scenario(given->scenario, given->overrides);
    const std::vector<MeshSurface> surfaces = wall_surfaces(scenario.settings, given->scenario);
    io::prepare_output_directory(given->output_directory);
    std::cout << "# the walls of " << given->scenario << " as meshes; in a scenario:\n[container]\nkind = \"mesh\"\n";
    for (const auto& surface : surfaces) {
      const std::filesystem::path file =
          std::filesystem::absolute(std::filesystem::path(given->output_directory) / (surface.name + ".stl"));
      io::write_stl(file, surface.mesh, surface.name);
      std::cout << fmt::format("\n[[mesh.surfaces]]\nname = \"{}\"\nfile = \"{}\"{}\n", surface.name, file.string(),
                               surface.gate ? "\ngate = true" : "");
    }
    return 0;
  };
  return {shape, shape_it};
}

}  // namespace hopperdem::app
