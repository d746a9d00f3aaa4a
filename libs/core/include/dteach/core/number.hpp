#pragma once
/// Locale-free number text shared by messages, every YAML/CSV writer and every reader of numbers
/// typed as text (YAML scalars, `--set k=v`, `--fix k=v`).
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>

namespace dteach {

/// Shortest decimal form that reads back to the same double (std::to_chars): files written with
/// it round-trip bit-exactly, and messages show the value the user typed.
[[nodiscard]] inline std::string format_shortest(double v) {
  std::array<char, 32> buf{};
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return {buf.data(), res.ptr};
}

/// `v` with `digits` decimals ("%.*f"), however long: a fixed-size buffer cut 1e60 to its first
/// digits, which read as a smaller number.
[[nodiscard]] inline std::string format_fixed(double v, int digits) {
  const int n = std::snprintf(nullptr, 0, "%.*f", digits, v);
  std::string text(static_cast<std::size_t>(n > 0 ? n : 0), '\0');
  std::snprintf(text.data(), text.size() + 1, "%.*f", digits, v);
  return text;
}

/// The double spelled by all of `text`, read as std::from_chars reads it: exact and locale-free,
/// "nan" and "inf" accepted, no leading '+' and no surrounding spaces. nullopt for anything else,
/// including a value out of range ("1e999").
[[nodiscard]] inline std::optional<double> parse_number(std::string_view text) noexcept {
  double v = 0.0;
  const char* end = text.data() + text.size();
  const auto res = std::from_chars(text.data(), end, v);
  if (text.empty() || res.ec != std::errc() || res.ptr != end) return std::nullopt;
  return v;
}

/// As parse_number(), finite values only: nullopt also for "nan" and "inf".
[[nodiscard]] inline std::optional<double> parse_finite(std::string_view text) noexcept {
  const std::optional<double> v = parse_number(text);
  if (!v || !std::isfinite(*v)) return std::nullopt;
  return v;
}

}  // namespace dteach
