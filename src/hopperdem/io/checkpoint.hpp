#pragma once
// The checkpoint file: a fixed header (magic, format version, dimension, payload length and
// CRC-32), then the payload an ArchiveWriter made. Written atomically as the payload is made
// (never held whole); read with every field of the header checked, so a truncated, corrupted
// or foreign file is a clear CheckpointError.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>

#include "hopperdem/io/atomic_file.hpp"

namespace hopperdem::io {

// 2: the experiment's state before the engine's; 3: a spread engine saved rank by rank; 4: a sliding
// gate's motion; 5: the coarse-grained fields' sums; 6: species, put-off particles' sizes and the
// clogs; 7: the rolling histories; 8: the cohesion model's bonds; 9: periodic images; 10: fixed
// particles
inline constexpr std::uint32_t kCheckpointFormatVersion = 10;
// The first string of the payload of Python's Engine.checkpoint (a run's starts with its
// version): what tells the two apart.
inline constexpr std::string_view kEngineCheckpointMark = "hopperdem.Engine checkpoint";

// A checked checkpoint file. Its payload lies in the bytes read (a mapping of the file, not a
// copy: a checkpoint of millions of particles is large, and every rank of a resumed run reads it).
struct CheckpointFile {
  int dimension = 3;
  std::string_view payload() const { return payload_; }

  std::shared_ptr<const void> storage;  // what payload_ points into
  std::string_view payload_;
};

// Writes a checkpoint as its payload is made (an ArchiveWriter's sink): the header's place
// first, the payload after it with its CRC-32 summed on the way, then finish() writes the
// header and publishes the file. Unfinished, it leaves nothing under `path`.
class CheckpointWriter {
public:
  CheckpointWriter(const std::filesystem::path& path, int dimension);
  void append(std::string_view payload_piece);
  void finish();

private:
  AtomicFile file_;
  int dimension_;
  std::uint64_t payload_bytes_ = 0;
  std::uint32_t crc_;
};

// The whole file's bytes (header and payload), for tests and the fuzzer.
std::string encode_checkpoint(int dimension, std::string_view payload);
// Checks the bytes of a checkpoint file; `source` names it in errors.
CheckpointFile decode_checkpoint(std::string bytes, const std::string& source);
CheckpointFile read_checkpoint(const std::filesystem::path& path);

}  // namespace hopperdem::io
