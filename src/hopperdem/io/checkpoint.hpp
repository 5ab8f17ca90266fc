#pragma once
// The checkpoint file: a fixed header (magic, format version, dimension, payload length and
// CRC-32), then the payload an ArchiveWriter made. Written atomically; read with every field
// of the header checked, so a truncated, corrupted or foreign file is a clear CheckpointError.
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace hopperdem::io {

inline constexpr std::uint32_t kCheckpointFormatVersion = 2;  // 2: the experiment's state before the engine's

// A checked checkpoint file: its bytes and where the payload lies in them (not copied: a
// checkpoint of millions of particles is large).
struct CheckpointFile {
  int dimension = 3;
  std::string bytes;
  std::string_view payload() const;
};

// The file's header for a payload: the file is the header, then the payload.
std::string checkpoint_header(int dimension, std::string_view payload);
// The whole file's bytes (header and payload), for tests and the fuzzer.
std::string encode_checkpoint(int dimension, std::string_view payload);
// Checks the bytes of a checkpoint file; `source` names it in errors.
CheckpointFile decode_checkpoint(std::string bytes, const std::string& source);

void write_checkpoint(const std::filesystem::path& path, int dimension, std::string_view payload);
CheckpointFile read_checkpoint(const std::filesystem::path& path);

}  // namespace hopperdem::io
