#pragma once
// A binary archive for checkpoints: each stateful class lists its fields once, in a
// `transfer(Archive&)` member that both saves (ArchiveWriter) and loads (ArchiveReader).
// Values are stored as their bytes (the checkpoint is read back by the same build on the same
// kind of machine: the format version and program version say which). The reader checks every
// length against the bytes left, and every flag and enumeration against its range, so a
// damaged payload is a CheckpointError, never an out-of-bounds read or a huge allocation.
#include <array>
#include <cstdint>
#include <cstring>
#include <functional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "hopperdem/errors.hpp"

namespace hopperdem::io {

// Saves into memory (bytes(): tests, the fuzzer), or hands its bytes to a sink as they come,
// in pieces of about kPiece bytes (a checkpoint file): then the payload is never held whole,
// however large the run.
class ArchiveWriter {
public:
  static constexpr bool loading = false;
  using Sink = std::function<void(std::string_view)>;
  static constexpr std::size_t kPiece = std::size_t{1} << 20;

  ArchiveWriter() = default;
  explicit ArchiveWriter(Sink sink) : sink_(std::move(sink)) {}

  template <class T>
  void operator()(const T& value) {
    if constexpr (std::is_same_v<T, std::string>) {
      length(value.size());
      put(value.data(), value.size());
    } else if constexpr (requires { value.size(); value.data(); typename T::value_type; } &&
                         !std::is_trivially_copyable_v<T>) {  // std::vector
      length(value.size());
      if constexpr (std::is_trivially_copyable_v<typename T::value_type> &&
                    !std::is_same_v<typename T::value_type, bool>)
        put(value.data(), value.size() * sizeof(typename T::value_type));
      else
        for (const auto& element : value) (*this)(element);
    } else {
      static_assert(std::is_trivially_copyable_v<T>, "a type without transfer() must be plain bytes");
      put(&value, sizeof value);
    }
  }
  // A value that must lie in [0, count) when read back (flags, enumerations).
  template <class T>
  void bounded(const T& value, std::uint32_t) {
    (*this)(static_cast<std::uint32_t>(value));
  }
  // With a sink: hands it what is still held (call once the last value is in).
  void flush() {
    if (sink_ && !held_.empty()) sink_(held_);
    held_.clear();
  }
  // Without a sink: everything saved.
  const std::string& bytes() const { return held_; }
  std::uint64_t bytes_saved() const { return saved_; }

private:
  void length(std::size_t n) { (*this)(static_cast<std::uint64_t>(n)); }
  void put(const void* data, std::size_t n) {
    saved_ += n;
    const auto* bytes = static_cast<const char*>(data);
    if (!sink_) {
      held_.append(bytes, n);
      return;
    }
    if (held_.size() + n > kPiece) flush();
    if (n >= kPiece)
      sink_(std::string_view(bytes, n));  // a large field goes straight through
    else
      held_.append(bytes, n);
  }
  Sink sink_;
  std::string held_;
  std::uint64_t saved_ = 0;
};

class ArchiveReader {
public:
  static constexpr bool loading = true;

  explicit ArchiveReader(std::string_view bytes, std::string source) : bytes_(bytes), source_(std::move(source)) {}

  template <class T>
  void operator()(T& value) {
    if constexpr (std::is_same_v<T, std::string>) {
      const std::size_t n = size(1);
      value.assign(take(n), n);
    } else if constexpr (requires { value.size(); value.data(); typename T::value_type; } &&
                         !std::is_trivially_copyable_v<T>) {  // std::vector
      using Element = typename T::value_type;
      static_assert(!std::is_same_v<Element, bool>, "store flags as char");
      const std::size_t n = size(std::is_trivially_copyable_v<Element> ? sizeof(Element) : 1);
      value.resize(n);
      if constexpr (std::is_trivially_copyable_v<Element>) {
        if (n > 0)  // an empty vector's data() may be null, which memcpy must not get
          std::memcpy(static_cast<void*>(value.data()), take(n * sizeof(Element)), n * sizeof(Element));
      }
      else
        for (auto& element : value) (*this)(element);
    } else {
      static_assert(std::is_trivially_copyable_v<T>, "a type without transfer() must be plain bytes");
      static_assert(!std::is_same_v<T, bool> && !std::is_enum_v<T>, "read flags and enumerations with bounded()");
      std::memcpy(static_cast<void*>(&value), take(sizeof value), sizeof value);
    }
  }
  template <class T>
  void bounded(T& value, std::uint32_t count) {
    std::uint32_t raw = 0;
    (*this)(raw);
    if (raw >= count) fail("a flag or choice out of range");
    value = static_cast<T>(raw);
  }
  bool at_end() const { return position_ == bytes_.size(); }
  [[noreturn]] void fail(const std::string& what) const {
    throw CheckpointError("checkpoint '" + source_ + "' is damaged: " + what + " at byte " + std::to_string(position_));
  }

private:
  // A length, checked against the bytes left (each element takes at least `element_bytes`).
  std::size_t size(std::size_t element_bytes) {
    std::uint64_t n = 0;
    (*this)(n);
    if (n > (bytes_.size() - position_) / element_bytes) fail("a length beyond the end of the data");
    return static_cast<std::size_t>(n);
  }
  const char* take(std::size_t n) {
    if (n > bytes_.size() - position_) fail("the data ends early");
    const char* at = bytes_.data() + position_;
    position_ += n;
    return at;
  }
  std::string_view bytes_;
  std::string source_;
  std::size_t position_ = 0;
};

}  // namespace hopperdem::io
