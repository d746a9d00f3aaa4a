#pragma once
// Synthetic host samples for the behaviour tests: 100 Hz, 7 joints, contact torque built from
// half-sine taps and trapezoid pushes on one joint, q / dq given by the test.
#include <cmath>
#include <numbers>
#include <vector>

#include "dteach/core/types.hpp"

namespace dteach::test {

inline constexpr int kDof = 7;
inline constexpr double kDt = 0.01;

struct Pulse {
  int joint = 0;
  double t0 = 0.0;         ///< start [s]
  double duration = 0.04;  ///< [s]
  double peak = 20.0;      ///< [Nm]
  bool trapezoid = false;  ///< push: ramps of duration/4, plateau
};

/// Contact torque at t of a set of pulses.
inline JointVector torque_at(double t, const std::vector<Pulse>& pulses) {
  JointVector f = JointVector::Zero(kDof);
  for (const Pulse& p : pulses) {
    const double u = (t - p.t0) / p.duration;
    if (u <= 0.0 || u >= 1.0) continue;
    double v = 0.0;
    if (p.trapezoid) {
      v = u < 0.25 ? u / 0.25 : (u > 0.75 ? (1.0 - u) / 0.25 : 1.0);
    } else {
      v = std::sin(std::numbers::pi * u);
    }
    f[p.joint] += p.peak * v;
  }
  return f;
}

/// A double tap: two equal half-sines `interval` apart (peaks on the 10 ms grid when t0 is).
inline std::vector<Pulse> double_tap(int joint, double t0, double interval = 0.2,
                                     double peak = 20.0) {
  return {{joint, t0, 0.04, peak, false}, {joint, t0 + interval, 0.04, peak, false}};
}

}  // namespace dteach::test
