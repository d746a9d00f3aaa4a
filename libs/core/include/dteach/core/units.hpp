#pragma once
/// Unit conversions. dteach computes in SI (s, rad, rad/s, Nm); degrees appear only in
/// user-facing parameters that the paper states in degrees (e_v).
#include <numbers>

namespace dteach::units {

inline constexpr double kDegToRad = std::numbers::pi / 180.0;
inline constexpr double kRadToDeg = 180.0 / std::numbers::pi;
/// False activations are counted per hour of log [s/h].
inline constexpr double kSecondsPerHour = 3600.0;

[[nodiscard]] constexpr double deg_to_rad(double deg) noexcept { return deg * kDegToRad; }
[[nodiscard]] constexpr double rad_to_deg(double rad) noexcept { return rad * kRadToDeg; }

}  // namespace dteach::units
