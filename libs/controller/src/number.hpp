#pragma once
// Number formatting shared by the controller's messages and YAML writer (internal).
#include "dteach/core/number.hpp"
#include <array>
#include <charconv>
#include <string>

namespace dteach::controller::detail {

/// Shortest round-trip decimal form, locale-free (to_chars), so YAML written by to_yaml() reads
/// back bit-exactly and messages show the value the user typed.
inline std::string shortest(double v) {
  return format_shortest(v);
}

}  // namespace dteach::controller::detail
