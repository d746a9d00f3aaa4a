// Shared helpers of the signal generator's tests (signals_options_test, signals_io_test,
// signals_generate_test, signals_episodes_test, signals_report_test): option presets, bit-exact
// log comparison, error messages and measurements taken from the generated samples. Test-only;
// inline so each test uses what it needs.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstring>
#include <functional>
#include <numbers>
#include <string>
#include <vector>

#include "dteach/core/error.hpp"
#include "dteach/log/log.hpp"
#include "dteach/sim/signals.hpp"

namespace dteach::sim::signals_fixture {

using log::BehaviorState;
using log::Index;
using log::JointLog;
using log::LabelKind;

inline constexpr double kRadToDeg = 180.0 / std::numbers::pi;

inline SignalOptions noiseless(SignalOptions o = {}) {
  o.noise.tau_std = {0.0};
  o.noise.dq_std = 0.0;
  return o;
}

/// Only the given counts of events (every other kind 0).
inline SignalOptions only(int double_taps, int single_taps, int pseudo, int push, int teaching) {
  SignalOptions o;
  o.events.double_tap.count = double_taps;
  o.events.single_tap.count = single_taps;
  o.events.pseudo_double_tap.count = pseudo;
  o.events.push.count = push;
  o.events.teaching.count = teaching;
  return o;
}

template <typename M>
inline bool same_bytes(const M& a, const M& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return false;
  const auto bytes = static_cast<std::size_t>(a.size()) * sizeof(typename M::Scalar);
  return bytes == 0 || std::memcmp(a.data(), b.data(), bytes) == 0;
}

inline bool same_log(const JointLog& a, const JointLog& b) {
  if (!same_bytes(a.samples.t, b.samples.t) || !same_bytes(a.samples.state, b.samples.state)) {
    return false;
  }
  for (log::Channel c : log::kAllChannels) {
    if (!same_bytes(a.samples[c], b.samples[c])) return false;
  }
  return a.labels == b.labels && a.meta == b.meta && a.layout == b.layout;
}

inline std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "<no ConfigError>";
}

/// Integral of ||row|| dt over the samples with t in (t_end - window, t_end] (the recognizer's
/// rectangle rule: each sample contributes its norm times the dt before it).
inline double window_integral(const JointLog& lg, const SampleMatrix& m, double t_end,
                              double window) {
  double acc = 0.0;
  const auto& t = lg.t();
  for (Index i = 1; i < lg.size(); ++i) {
    if (t[i] <= t_end - window) continue;
    if (t[i] > t_end) break;
    acc += m.row(i).norm() * (t[i] - t[i - 1]);
  }
  return acc;
}

struct Peak {
  double t;
  double value;
};

/// Local maxima of |x| (strictly above the previous sample, not below the next) above `floor`,
/// for samples with t in [a, b].
inline std::vector<Peak> peaks(const JointLog& lg, int joint0, double a, double b, double floor) {
  std::vector<Peak> out;
  const auto& t = lg.t();
  const auto& x = lg.tau_ext();
  for (Index i = 1; i + 1 < lg.size(); ++i) {
    if (t[i] < a || t[i] > b) continue;
    const double v = std::abs(x(i, joint0));
    if (v > floor && v > std::abs(x(i - 1, joint0)) && v >= std::abs(x(i + 1, joint0))) {
      out.push_back({t[i], v});
    }
  }
  return out;
}

}  // namespace dteach::sim::signals_fixture
