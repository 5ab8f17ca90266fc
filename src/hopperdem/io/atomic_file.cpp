#include "hopperdem/io/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <string>
#include <system_error>

#include <fmt/format.h>

#include "hopperdem/io/errors.hpp"

namespace hopperdem::io {
namespace {

std::error_code last_error() { return {errno, std::generic_category()}; }

// Writes all of the parts in order and forces them to disk, so the rename never publishes a
// file whose data is still only in the page cache.
std::error_code write_and_sync(int descriptor, std::initializer_list<std::string_view> parts) {
  for (std::string_view contents : parts)
    while (!contents.empty()) {
      const ssize_t written = ::write(descriptor, contents.data(), contents.size());
      if (written < 0) {
        if (errno == EINTR) continue;
        return last_error();  // e.g. ENOSPC after a partial write on a full disk
      }
      // A regular file never accepts zero bytes of a non-empty write; guard against spinning.
      if (written == 0) return std::make_error_code(std::errc::io_error);
      contents.remove_prefix(static_cast<std::size_t>(written));
    }
  if (::fsync(descriptor) != 0) return last_error();
  return {};
}

// Returns the reason instead of throwing, so each caller can word the message for its user.
std::error_code try_write_file_atomically(const std::filesystem::path& path,
                                          std::initializer_list<std::string_view> parts) {
  // Same folder as the target, so the rename stays on one file system and is atomic; the pid
  // keeps two runs writing into one folder from sharing a temporary file.
  std::filesystem::path temporary = path;
  temporary += ".tmp." + std::to_string(::getpid());

  const int descriptor = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (descriptor < 0) return last_error();
  std::error_code error = write_and_sync(descriptor, parts);
  if (::close(descriptor) != 0 && !error) error = last_error();
  if (!error) std::filesystem::rename(temporary, path, error);
  if (error) {
    std::error_code ignored;  // the original failure is the one worth reporting
    std::filesystem::remove(temporary, ignored);
  }
  return error;
}

}  // namespace

void write_file_atomically(const std::filesystem::path& path, std::string_view contents) {
  write_file_atomically(path, {contents});
}

void write_file_atomically(const std::filesystem::path& path, std::initializer_list<std::string_view> parts) {
  if (const std::error_code error = try_write_file_atomically(path, parts)) {
    throw OutputError(fmt::format("cannot write '{}': {}", path.string(), error.message()));
  }
}

void remove_stale_temporaries(const std::filesystem::path& dir) {
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator(dir, error)) {
    const std::string name = entry.path().filename().string();
    const std::size_t at = name.rfind(".tmp.");
    if (at == std::string::npos || at + 5 == name.size() || !entry.is_regular_file(error)) continue;
    if (name.find_first_not_of("0123456789", at + 5) == std::string::npos) std::filesystem::remove(entry.path(), error);
  }
}

void prepare_output_directory(const std::filesystem::path& dir) {
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  // Probing now turns a read-only or full output folder into an error before the run starts,
  // instead of after hours of simulation at the first snapshot.
  if (!error) {
    const std::filesystem::path probe = dir / (".write-probe." + std::to_string(::getpid()));
    error = try_write_file_atomically(probe, {"probe\n"});
    if (!error) std::filesystem::remove(probe, error);
  }
  if (error) {
    throw OutputError(
        fmt::format("output folder '{}' cannot be written: {}", dir.string(), error.message()));
  }
}

}  // namespace hopperdem::io
