#pragma once
// Outputs are written to a temporary file beside the target and renamed over it, so a crash
// never leaves a half-written file under the final name.
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <string_view>

namespace hopperdem::io {

// A file written piece by piece under a temporary name and published whole by commit(): a
// writer that fails or is destroyed before commit() leaves nothing under `path`. Each method
// throws OutputError naming the path.
class AtomicFile {
public:
  explicit AtomicFile(std::filesystem::path path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  void append(std::string_view bytes);
  void overwrite(std::uint64_t offset, std::string_view bytes);  // bytes already appended
  // Forces the data to disk, then renames the file over `path`.
  void commit();

private:
  [[noreturn]] void fail(std::error_code error);
  std::filesystem::path path_, temporary_;
  int descriptor_ = -1;
};

// Writes `contents` to `path` atomically; throws OutputError naming the path on failure.
void write_file_atomically(const std::filesystem::path& path, std::string_view contents);
// The same for a file made of several parts, written one after another (no joined copy).
void write_file_atomically(const std::filesystem::path& path, std::initializer_list<std::string_view> parts);

// Removes the temporary files a killed writer left in `dir` (not its subfolders): names that
// end in ".tmp.<pid>", as write_file_atomically makes them. The finished files are untouched.
void remove_stale_temporaries(const std::filesystem::path& dir);

// Creates `dir` (and parents) and checks that a file can be written in it; throws OutputError.
void prepare_output_directory(const std::filesystem::path& dir);

}  // namespace hopperdem::io
