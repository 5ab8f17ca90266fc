#include "hopperdem/io/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <string>
#include <system_error>
#include <utility>

#include <fmt/format.h>

#include "hopperdem/errors.hpp"

namespace hopperdem::io {
namespace {

std::error_code last_error() { return {errno, std::generic_category()}; }

// Writes all of `contents` at `offset` (or at the end, offset < 0).
std::error_code write_all(int descriptor, std::string_view contents, off_t offset = -1) {
  while (!contents.empty()) {
    const ssize_t written = offset < 0 ? ::write(descriptor, contents.data(), contents.size())
                                       : ::pwrite(descriptor, contents.data(), contents.size(), offset);
    if (written < 0) {
      if (errno == EINTR) continue;
      return last_error();  // e.g. ENOSPC after a partial write on a full disk
    }
    // A regular file never accepts zero bytes of a non-empty write; guard against spinning.
    if (written == 0) return std::make_error_code(std::errc::io_error);
    contents.remove_prefix(static_cast<std::size_t>(written));
    if (offset >= 0) offset += written;
  }
  return {};
}

// Same folder as the target, so the rename stays on one file system and is atomic; the pid
// keeps two runs writing into one folder from sharing a temporary file.
std::filesystem::path temporary_for(const std::filesystem::path& path) {
  std::filesystem::path temporary = path;
  temporary += ".tmp." + std::to_string(::getpid());
  return temporary;
}

int open_temporary(const std::filesystem::path& temporary) {
  return ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
}

// Forces the data to disk (so the rename never publishes a file whose data is still only in
// the page cache), closes it and renames it over `path`; on failure removes the temporary.
std::error_code publish(int descriptor, const std::filesystem::path& temporary, const std::filesystem::path& path,
                        std::error_code error) {
  if (!error && ::fsync(descriptor) != 0) error = last_error();
  if (::close(descriptor) != 0 && !error) error = last_error();
  if (!error) std::filesystem::rename(temporary, path, error);
  if (error) {
    std::error_code ignored;  // the original failure is the one worth reporting
    std::filesystem::remove(temporary, ignored);
  }
  return error;
}

// The probe of an output folder: returns the reason instead of throwing, for a message about
// the folder.
std::error_code try_write_file_atomically(const std::filesystem::path& path, std::string_view contents) {
  const std::filesystem::path temporary = temporary_for(path);
  const int descriptor = open_temporary(temporary);
  if (descriptor < 0) return last_error();
  return publish(descriptor, temporary, path, write_all(descriptor, contents));
}

}  // namespace

AtomicFile::AtomicFile(std::filesystem::path path) : path_(std::move(path)), temporary_(temporary_for(path_)) {
  descriptor_ = open_temporary(temporary_);
  if (descriptor_ < 0) fail(last_error());
}

AtomicFile::~AtomicFile() {
  if (descriptor_ < 0) return;
  ::close(descriptor_);
  std::error_code ignored;
  std::filesystem::remove(temporary_, ignored);
}

void AtomicFile::append(std::string_view bytes) {
  if (const std::error_code error = write_all(descriptor_, bytes)) fail(error);
}

void AtomicFile::overwrite(std::uint64_t offset, std::string_view bytes) {
  if (const std::error_code error = write_all(descriptor_, bytes, static_cast<off_t>(offset))) fail(error);
}

void AtomicFile::commit() {
  const int descriptor = std::exchange(descriptor_, -1);
  if (const std::error_code error = publish(descriptor, temporary_, path_, {})) fail(error);
}

void AtomicFile::fail(std::error_code error) {
  if (descriptor_ >= 0) ::close(std::exchange(descriptor_, -1));
  std::error_code ignored;
  std::filesystem::remove(temporary_, ignored);
  throw OutputError(fmt::format("cannot write '{}': {}", path_.string(), error.message()));
}

void write_file_atomically(const std::filesystem::path& path, std::string_view contents) {
  write_file_atomically(path, {contents});
}

void write_file_atomically(const std::filesystem::path& path, std::initializer_list<std::string_view> parts) {
  AtomicFile file(path);
  for (std::string_view part : parts) file.append(part);
  file.commit();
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
    error = try_write_file_atomically(probe, "probe\n");
    if (!error) std::filesystem::remove(probe, error);
  }
  if (error) {
    throw OutputError(
        fmt::format("output folder '{}' cannot be written: {}", dir.string(), error.message()));
  }
}

}  // namespace hopperdem::io
