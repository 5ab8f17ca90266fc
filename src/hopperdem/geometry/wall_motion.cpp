#include "hopperdem/geometry/wall_motion.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "hopperdem/errors.hpp"

namespace hopperdem {

template <int D>
std::vector<int> patch_motions(const std::vector<WallPatch<D>>& patches, const std::vector<NamedMotion>& motions) {
  std::vector<int> motion_of(patches.size(), -1);
  std::vector<std::string> names;
  for (const WallPatch<D>& patch : patches)
    if (std::find(names.begin(), names.end(), patch.name) == names.end()) names.push_back(patch.name);
  for (std::size_t m = 0; m < motions.size(); ++m) {
    const std::string& wall = motions[m].wall;
    if (std::find(names.begin(), names.end(), wall) == names.end())
      throw InputError(fmt::format("a motion names the wall '{}', which this container has not (its walls: {})", wall,
                                   fmt::join(names, ", ")));
    if (std::any_of(motions.begin(), motions.begin() + m, [&](const NamedMotion& other) { return other.wall == wall; }))
      throw InputError(fmt::format("the wall '{}' is given two motions", wall));
    if (motions[m].motion.kind == MotionKind::none) continue;
    for (std::size_t w = 0; w < patches.size(); ++w) {
      if (patches[w].name != wall) continue;
      if (patches[w].is_gate)
        throw InputError(fmt::format("the wall '{}' is the gate, which opens at time.open: it takes no motion", wall));
      if constexpr (D == 3)
        if (std::holds_alternative<RevolvedSegment>(patches[w].shape))
          throw InputError(fmt::format("the wall '{}' is a surface of revolution of the analytic hopper, which "
                                       "cannot move: give it as a mesh (container.kind = \"mesh\", mesh.shape = \"cone\")",
                                       wall));
      motion_of[w] = static_cast<int>(m);
    }
  }
  return motion_of;
}

template std::vector<int> patch_motions(const std::vector<WallPatch<2>>&, const std::vector<NamedMotion>&);
template std::vector<int> patch_motions(const std::vector<WallPatch<3>>&, const std::vector<NamedMotion>&);

}  // namespace hopperdem
