#pragma once
// Hand-built test signals: exact half-sine taps placed so their peaks fall on sample times.
#include <cmath>
#include <numbers>
#include <vector>

#include "dteach/log/log.hpp"

namespace dteach::recognizer::test {

struct Signal {
  int dof = 7;
  std::vector<double> t;
  std::vector<std::vector<double>> dq;  // [sample][joint]
  std::vector<std::vector<double>> f;   // [sample][joint]

  static Signal uniform(double duration, double dt, int dof = 7) {
    Signal s;
    s.dof = dof;
    const auto n = static_cast<size_t>(std::llround(duration / dt)) + 1;
    for (size_t i = 0; i < n; ++i) s.t.push_back(static_cast<double>(i) * dt);
    s.dq.assign(n, std::vector<double>(static_cast<size_t>(dof), 0.0));
    s.f.assign(n, std::vector<double>(static_cast<size_t>(dof), 0.0));
    return s;
  }

  /// Half-sine of `width` [s] and `peak` [Nm] on `joint` (0-based), centred on `t_peak`.
  void tap(int joint, double t_peak, double peak, double width = 0.03) {
    for (size_t i = 0; i < t.size(); ++i) {
      const double x = (t[i] - (t_peak - width / 2)) / width;
      if (x > 0 && x < 1) f[i][static_cast<size_t>(joint)] += peak * std::sin(std::numbers::pi * x);
    }
  }

  /// Decaying oscillation starting at t0 on `joint`: A e^{-zeta w (t-t0)} sin(w_d (t-t0)).
  void resonance(int joint, double t0, double amp, double hz, double zeta) {
    const double w = 2 * std::numbers::pi * hz;
    const double wd = w * std::sqrt(1 - zeta * zeta);
    for (size_t i = 0; i < t.size(); ++i) {
      const double u = t[i] - t0;
      if (u > 0)
        f[i][static_cast<size_t>(joint)] += amp * std::exp(-zeta * w * u) * std::sin(wd * u);
    }
  }

  void constant_force(int joint, double value) {
    for (auto& row : f) row[static_cast<size_t>(joint)] += value;
  }
  void constant_velocity(int joint, double value) {
    for (auto& row : dq) row[static_cast<size_t>(joint)] = value;
  }

  [[nodiscard]] log::JointLog to_log() const {
    log::JointLog out;
    out.meta.name = "test";
    out.meta.dof = dof;
    out.layout.dof = dof;
    out.layout.set_channel(log::Channel::tau_ext, true);
    out.samples.resize(out.layout, static_cast<Eigen::Index>(t.size()));
    for (size_t i = 0; i < t.size(); ++i) {
      const auto r = static_cast<Eigen::Index>(i);
      out.samples.t[r] = t[i];
      for (int j = 0; j < dof; ++j) {
        out.samples[log::Channel::q](r, j) = 0.0;
        out.samples[log::Channel::dq](r, j) = dq[i][static_cast<size_t>(j)];
        out.samples[log::Channel::tau_ext](r, j) = f[i][static_cast<size_t>(j)];
      }
    }
    return out;
  }
};

}  // namespace dteach::recognizer::test
