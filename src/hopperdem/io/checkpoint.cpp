#include "hopperdem/io/checkpoint.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#include <fmt/format.h>
#include <zlib.h>

#include <cerrno>
#include <cstring>

#include "hopperdem/errors.hpp"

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

std::uint32_t crc_start() { return static_cast<std::uint32_t>(crc32(0L, Z_NULL, 0)); }

std::uint32_t crc_add(std::uint32_t crc, std::string_view bytes) {
  uLong sum = crc;
  // zlib takes at most 4 GiB a call
  for (std::size_t at = 0; at < bytes.size(); at += 1u << 30) {
    const std::size_t n = std::min<std::size_t>(bytes.size() - at, 1u << 30);
    sum = crc32(sum, reinterpret_cast<const Bytef*>(bytes.data() + at), static_cast<uInt>(n));
  }
  return static_cast<std::uint32_t>(sum);
}

std::string header_bytes(int dimension, std::uint64_t payload_bytes, std::uint32_t crc) {
  Header header{};
  std::memcpy(header.magic, kMagic, sizeof kMagic);
  header.version = kCheckpointFormatVersion;
  header.dimension = static_cast<std::uint32_t>(dimension);
  header.payload_bytes = payload_bytes;
  header.crc = crc;
  return std::string(reinterpret_cast<const char*>(&header), sizeof header);
}

// Checks a whole file's bytes; returns its dimension.
int check(std::string_view bytes, const std::string& source) {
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
  if (crc_add(crc_start(), bytes.substr(sizeof header)) != header.crc)
    fail("is corrupted: its checksum (CRC-32) does not match its data");
  return static_cast<int>(header.dimension);
}

}  // namespace

CheckpointWriter::CheckpointWriter(const std::filesystem::path& path, int dimension)
    : file_(path), dimension_(dimension), crc_(crc_start()) {
  file_.append(header_bytes(dimension, 0, 0));  // its place; finish() writes it
}

void CheckpointWriter::append(std::string_view payload_piece) {
  file_.append(payload_piece);
  crc_ = crc_add(crc_, payload_piece);
  payload_bytes_ += payload_piece.size();
}

void CheckpointWriter::finish() {
  file_.overwrite(0, header_bytes(dimension_, payload_bytes_, crc_));
  file_.commit();
}

std::string encode_checkpoint(int dimension, std::string_view payload) {
  return header_bytes(dimension, payload.size(), crc_add(crc_start(), payload)) + std::string(payload);
}

CheckpointFile decode_checkpoint(std::string bytes, const std::string& source) {
  auto held = std::make_shared<const std::string>(std::move(bytes));
  CheckpointFile file;
  file.dimension = check(*held, source);
  file.payload_ = std::string_view(*held).substr(sizeof(Header));
  file.storage = std::move(held);
  return file;
}

CheckpointFile read_checkpoint(const std::filesystem::path& path) {
  const int descriptor = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  struct stat status {};
  if (descriptor < 0 || ::fstat(descriptor, &status) != 0 || !S_ISREG(status.st_mode)) {
    if (descriptor >= 0) ::close(descriptor);
    throw CheckpointError(fmt::format("cannot read checkpoint '{}': no such file or not readable", path.string()));
  }
  const auto size = static_cast<std::size_t>(status.st_size);
  void* mapped = size > 0 ? ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE, descriptor, 0) : nullptr;
  ::close(descriptor);  // the mapping stays
  if (mapped == MAP_FAILED)
    throw CheckpointError(fmt::format("cannot read checkpoint '{}': {}", path.string(), std::strerror(errno)));
  std::shared_ptr<const void> storage(mapped, [size](const void* at) {
    if (at) ::munmap(const_cast<void*>(at), size);
  });
  const std::string_view bytes(static_cast<const char*>(mapped), size);
  CheckpointFile file;
  file.dimension = check(bytes, path.string());
  file.payload_ = bytes.substr(sizeof(Header));
  file.storage = std::move(storage);
  return file;
}

}  // namespace hopperdem::io
