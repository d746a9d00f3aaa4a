#pragma once
/// Locale-free number text shared by messages and every YAML/CSV writer.
#include <array>
#include <charconv>
#include <string>

namespace dteach {

/// Shortest decimal form that reads back to the same double (std::to_chars): files written with
/// it round-trip bit-exactly, and messages show the value the user typed.
[[nodiscard]] inline std::string format_shortest(double v) {
  std::array<char, 32> buf{};
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return {buf.data(), res.ptr};
}

}  // namespace dteach
