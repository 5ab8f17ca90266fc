#include "hopperdem/io/checkpoint.hpp"

#include <fmt/format.h>
#include <zlib.h>

#include <cstring>
#include <fstream>
#include <iterator>

#include "hopperdem/io/atomic_file.hpp"
#include "hopperdem/io/errors.hpp"

namespace hopperdem::io {
namespace {

constexpr char kMagic[8] = {'H', 'D', 'E', 'M', 'C', 'K', 'P', 'T'};

struct Header {
  char magic[8];
  std::uint32_t version;
  std::uint32_t dimension;
  std::uint64_t payload_bytes;
  std::uint32_t crc;
  std::uint32_t reserved;
};
static_assert(sizeof(Header) == 32);

std::uint32_t crc_of(std::string_view bytes) {
  uLong crc = crc32(0L, Z_NULL, 0);
  // zlib takes at most 4 GiB a call
  for (std::size_t at = 0; at < bytes.size(); at += 1u << 30) {
    const std::size_t n = std::min<std::size_t>(bytes.size() - at, 1u << 30);
    crc = crc32(crc, reinterpret_cast<const Bytef*>(bytes.data() + at), static_cast<uInt>(n));
  }
  return static_cast<std::uint32_t>(crc);
}

}  // namespace

std::string_view CheckpointFile::payload() const { return std::string_view(bytes).substr(sizeof(Header)); }

std::string checkpoint_header(int dimension, std::string_view payload) {
  Header header{};
  std::memcpy(header.magic, kMagic, sizeof kMagic);
  header.version = kCheckpointFormatVersion;
  header.dimension = static_cast<std::uint32_t>(dimension);
  header.payload_bytes = payload.size();
  header.crc = crc_of(payload);
  return std::string(reinterpret_cast<const char*>(&header), sizeof header);
}

std::string encode_checkpoint(int dimension, std::string_view payload) {
  return checkpoint_header(dimension, payload) + std::string(payload);
}

CheckpointFile decode_checkpoint(std::string bytes, const std::string& source) {
  auto fail = [&](const std::string& what) { throw CheckpointError(fmt::format("checkpoint '{}' {}", source, what)); };
  Header header;
  if (bytes.size() < sizeof header) {
    if (bytes.size() >= sizeof kMagic && std::memcmp(bytes.data(), kMagic, sizeof kMagic) == 0)
      fail(fmt::format("is truncated: {} bytes, shorter than its {}-byte header", bytes.size(), sizeof header));
    fail("is not a hopperdem checkpoint (too short, no header)");
  }
  std::memcpy(&header, bytes.data(), sizeof header);
  if (std::memcmp(header.magic, kMagic, sizeof kMagic) != 0) fail("is not a hopperdem checkpoint (wrong magic bytes)");
  if (header.version != kCheckpointFormatVersion)
    fail(fmt::format("has format version {}; this hopperdem reads version {} only (resume it with the hopperdem "
                     "that wrote it)",
                     header.version, kCheckpointFormatVersion));
  if (header.dimension != 2 && header.dimension != 3) fail(fmt::format("has dimension {}", header.dimension));
  const std::uint64_t available = bytes.size() - sizeof header;
  if (available < header.payload_bytes)
    fail(fmt::format("is truncated: {} of its {} bytes of data are there", available, header.payload_bytes));
  if (available > header.payload_bytes)
    fail(fmt::format("has {} bytes after its end (two files written into one?)", available - header.payload_bytes));
  CheckpointFile file{static_cast<int>(header.dimension), std::move(bytes)};
  if (crc_of(file.payload()) != header.crc) fail("is corrupted: its checksum (CRC-32) does not match its data");
  return file;
}

void write_checkpoint(const std::filesystem::path& path, int dimension, std::string_view payload) {
  write_file_atomically(path, {checkpoint_header(dimension, payload), payload});
}

CheckpointFile read_checkpoint(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CheckpointError(fmt::format("cannot read checkpoint '{}': no such file or not readable", path.string()));
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return decode_checkpoint(std::move(bytes), path.string());
}

}  // namespace hopperdem::io
