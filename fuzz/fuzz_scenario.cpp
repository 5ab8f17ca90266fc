// libFuzzer target: any bytes as a scenario file give Settings or an InputError, and a valid
// scenario's resolved settings are themselves a valid scenario that resolves the same.
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "hopperdem/errors.hpp"
#include "hopperdem/session/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const auto scenario = hopperdem::io::parse_scenario(text, "fuzz.toml");
    const std::string resolved = hopperdem::io::resolved_as_toml(scenario);
    const auto again = hopperdem::io::parse_scenario(resolved, "resolved.toml");
    if (hopperdem::io::resolved_as_toml(again) != resolved) std::abort();  // resolving is not idempotent
  } catch (const hopperdem::InputError&) {
  }
  return 0;
}
