#pragma once
// Private to dteach_model: the YAML keys of a 3x3 inertia matrix, shared by the calibration's
// links (calibration.cpp) and payloads (payload.cpp).
#include <array>
#include <string_view>

namespace dteach::model::detail {

/// Inertia keys and the entry each sets (and its mirror: the matrix is symmetric).
struct InertiaEntry {
  std::string_view key;
  int row, col;
};
inline constexpr std::array<InertiaEntry, 6> kInertia{
    {{"ixx", 0, 0}, {"ixy", 0, 1}, {"ixz", 0, 2}, {"iyy", 1, 1}, {"iyz", 1, 2}, {"izz", 2, 2}}};
inline constexpr std::array<std::string_view, 6> kInertiaKeys{"ixx", "ixy", "ixz",
                                                              "iyy", "iyz", "izz"};

}  // namespace dteach::model::detail
