// libFuzzer target: any bytes as a checkpoint file give a restored run or a CheckpointError
// (InputError); the same bytes as a payload behind a valid header and checksum reach the
// state reader itself, past the checksum that guards it in practice.
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <unistd.h>

#include "hopperdem/io/checkpoint.hpp"
#include "hopperdem/errors.hpp"
#include "hopperdem/session/run.hpp"

namespace {

void restore(std::string_view bytes, const hopperdem::RunOptions& options) {
  try {
    hopperdem::inspect_checkpoint(bytes, "fuzz.bin", options);
  } catch (const hopperdem::InputError&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const hopperdem::RunOptions options = [] {
    hopperdem::RunOptions o;
    o.output_directory = std::filesystem::temp_directory_path() / ("hopperdem-fuzz-" + std::to_string(getpid()));
    o.progress = false;
    return o;
  }();
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  restore(bytes, options);
  if (size > 0) {
    const int dimension = data[0] % 2 ? 3 : 2;
    restore(hopperdem::io::encode_checkpoint(dimension, bytes.substr(1)), options);
  }
  return 0;
}
