#pragma once
// A setting's reduced unit (the registry's unit strings) in SI, for a scenario written in SI
// (units.system = "SI", issue 41): its SI name and how many of it one reduced unit is.
#include <optional>
#include <string>
#include <string_view>

#include "hopperdem/sim/settings.hpp"

namespace hopperdem {

struct SiUnit {
  std::string name;  // "m", "s", "Pa", ...
  double per_reduced = 1;  // SI units in one reduced unit
};

// None for a dimensionless setting, an angle or a count.
inline std::optional<SiUnit> si_unit(std::string_view reduced, const PhysicalUnits& u) {
  const double d = u.diameter, t = u.time(), f = u.force();
  if (reduced == "sigma" || reduced == "sigma_ij") return SiUnit{"m", d};
  if (reduced == "sigma^3") return SiUnit{"m^3", d * d * d};
  if (reduced == "sqrt(sigma/g)") return SiUnit{"s", t};
  if (reduced == "sqrt(g sigma)") return SiUnit{"m/s", d / t};
  if (reduced == "g") return SiUnit{"m/s^2", u.gravity};
  if (reduced == "mg") return SiUnit{"N", f};
  if (reduced == "mg/sigma") return SiUnit{"N/m", f / d};
  if (reduced == "mg sigma") return SiUnit{"N m", f * d};
  if (reduced == "mg/sigma^2") return SiUnit{"Pa", f / (d * d)};
  if (reduced == "particles per sqrt(sigma/g)") return SiUnit{"particles/s", 1.0 / t};
  return std::nullopt;
}

}  // namespace hopperdem
