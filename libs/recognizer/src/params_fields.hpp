#pragma once
// The recognizer's parameter names, one list for `--set` (params.cpp) and the YAML reader
// (params_io.cpp), so the two cannot accept different keys.
#include <array>
#include <optional>
#include <string_view>

#include "dteach/recognizer/recognizer.hpp"

namespace dteach::recognizer::detail {

struct ScalarField {
  std::string_view key;
  double Params::*member;
};

/// Every parameter but c1 (the per-joint list), in the order files and messages list them.
inline constexpr std::array<ScalarField, 9> kScalarFields{{
    {"a", &Params::a},
    {"t1", &Params::t1},
    {"t2", &Params::t2},
    {"s", &Params::s},
    {"e_v", &Params::e_v},
    {"e_f", &Params::e_f},
    {"dip", &Params::dip},
    {"a_min", &Params::a_min},
    {"tau_r", &Params::tau_r},
}};

/// Every key of the `recognizer:` map and of `--set`.
inline constexpr std::array<std::string_view, 11> kKeys{
    "c1", "a", "t1", "t2", "s", "e_v", "e_f", "dip", "c2_mode", "a_min", "tau_r"};

/// The C2Mode named `text` (constant, decay); nullopt otherwise.
[[nodiscard]] inline std::optional<C2Mode> parse_c2_mode(std::string_view text) noexcept {
  if (text == "constant") return C2Mode::constant;
  if (text == "decay") return C2Mode::decay;
  return std::nullopt;
}

/// The scalar parameter named `key`; nullptr for c1 and for unknown keys.
[[nodiscard]] inline double* scalar_field(Params& p, std::string_view key) noexcept {
  for (const ScalarField& f : kScalarFields) {
    if (f.key == key) return &(p.*f.member);
  }
  return nullptr;
}

}  // namespace dteach::recognizer::detail
