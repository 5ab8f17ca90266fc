// libFuzzer target: any bytes as a particle file (2D and 3D) give records or an InputError.
#include <cstdint>
#include <string_view>

#include "hopperdem/errors.hpp"
#include "hopperdem/io/particle_csv.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  for (int dimension : {2, 3}) {
    try {
      hopperdem::io::parse_particle_csv(text, "fuzz.csv", dimension);
    } catch (const hopperdem::InputError&) {
    }
  }
  return 0;
}
