#pragma once
// Base64 (RFC 4648) for inline binary data: VTK XML arrays, images embedded in HTML reports.
#include <cstdint>
#include <string>
#include <string_view>

namespace hopperdem::io {

inline std::string base64_encode(std::string_view bytes) {
  constexpr std::string_view alphabet =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const auto byte = [&](std::size_t index) -> std::uint32_t {
    return index < bytes.size() ? static_cast<unsigned char>(bytes[index]) : 0;
  };
  std::string encoded;
  encoded.reserve((bytes.size() + 2) / 3 * 4);
  for (std::size_t index = 0; index < bytes.size(); index += 3) {
    const std::uint32_t group = byte(index) << 16 | byte(index + 1) << 8 | byte(index + 2);
    const std::size_t present = bytes.size() - index;  // 1 or 2 in a padded last group
    encoded += alphabet[group >> 18 & 63];
    encoded += alphabet[group >> 12 & 63];
    encoded += present > 1 ? alphabet[group >> 6 & 63] : '=';
    encoded += present > 2 ? alphabet[group & 63] : '=';
  }
  return encoded;
}

}  // namespace hopperdem::io
