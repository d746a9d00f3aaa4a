// Standstill offset removal of tau_ext (offset.hpp; docs/recognizer.md "Beyond the paper").
#include "dteach/recognizer/offset.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"
#include "dteach/core/validate.hpp"

namespace dteach::recognizer {

std::string_view to_string(ZeroOffset m) noexcept {
  switch (m) {
    case ZeroOffset::none:
      return "none";
    case ZeroOffset::start:
      return "start";
    case ZeroOffset::standstill:
      return "standstill";
  }
  return "invalid";
}

ZeroOffset parse_zero_offset(std::string_view text, std::string_view what) {
  for (ZeroOffset m : {ZeroOffset::none, ZeroOffset::start, ZeroOffset::standstill}) {
    if (text == to_string(m)) return m;
  }
  throw ConfigError(std::string(what) + " '" + display_value(text) +
                    "': expected none, start or standstill");
}

void OffsetParams::validate() const {
  const Validator v("offset removal");
  v.positive("still_window", still_window);
  v.positive("still_speed", still_speed);
  v.positive("still_band", still_band);
  v.positive("time_constant", time_constant);
  v.positive("max_rate", max_rate);
  v.in_range("gate", gate, above(0.0), at_most(1.0));
}

std::string describe(const OffsetParams& p) {
  if (p.mode == ZeroOffset::none) return {};
  return "offset removal: " + std::string(to_string(p.mode)) + " (still " +
         format_shortest(p.still_window) + " s; tracking tau " + format_shortest(p.time_constant) +
         " s, <= " + format_shortest(p.max_rate) + " Nm/s)";
}

OffsetRemover::OffsetRemover(OffsetParams params, std::span<const double> c1)
    : params_((params.validate(), params)), dof_(static_cast<int>(c1.size())) {
  const Validator v("offset removal");
  if (c1.empty() || c1.size() > static_cast<std::size_t>(kMaxJoints)) {
    v.fail("c1", std::to_string(c1.size()) + " thresholds; needs 1 to " +
                     std::to_string(kMaxJoints));
  }
  v.positive_each("c1", c1);
  std::copy(c1.begin(), c1.end(), c1_.begin());
}

std::span<const double> OffsetRemover::step(double t, std::span<const double> dq,
                                            std::span<const double> tau_ext,
                                            bool candidate_open) noexcept {
  OffsetState& s = state_;
  const auto n = static_cast<std::size_t>(dof_);
  const std::span<const double> out(out_.data(), n);
  bool finite = std::isfinite(t) && (!s.have_prev || t > s.t_prev);
  double speed2 = 0.0;
  for (std::size_t i = 0; i < n && finite; ++i) {
    finite = std::isfinite(dq[i]) && std::isfinite(tau_ext[i]);
    speed2 += dq[i] * dq[i];
  }
  if (params_.mode == ZeroOffset::none || !finite) {
    // A bad sample passes through (minus the bias it would have had) and breaks the quiet run:
    // nothing is known about the arm across it.
    if (params_.mode != ZeroOffset::none) {
      ++s.skipped;
      s.run_n = 0;
      s.still = false;
    }
    for (std::size_t i = 0; i < n; ++i) out_[i] = tau_ext[i] - s.bias[i];
    return out;
  }

  // Quiet: slow and close to the low-pass of the recent past (judged before this sample enters
  // it, so a tap's first sample already breaks the run).
  bool quiet = speed2 <= params_.still_speed * params_.still_speed;
  const double dt = s.have_prev ? t - s.t_prev : 0.0;
  const double a = std::min(1.0, dt / params_.still_window);
  for (std::size_t i = 0; i < n; ++i) {
    if (!s.have_prev) s.ref[i] = tau_ext[i];
    quiet = quiet && std::abs(tau_ext[i] - s.ref[i]) <= params_.still_band;
    s.ref[i] += (tau_ext[i] - s.ref[i]) * a;
  }
  s.have_prev = true;
  s.t_prev = t;
  if (quiet) {
    if (s.run_n == 0) {
      s.run_t0 = t;
      for (std::size_t i = 0; i < n; ++i) s.run_sum[i] = 0.0;
    }
    for (std::size_t i = 0; i < n; ++i) s.run_sum[i] += tau_ext[i];
    ++s.run_n;
  } else {
    s.run_n = 0;
  }
  // 1 ns of slack: a window of exactly still_window on decimal timestamps counts.
  s.still = quiet && t - s.run_t0 >= params_.still_window - 1e-9;

  const auto run_mean = [&] {
    const double k = static_cast<double>(s.run_n);
    for (std::size_t i = 0; i < n; ++i) s.bias[i] = s.run_sum[i] / k;
  };
  if (!s.initialized) {
    if (s.still) {
      run_mean();
      s.initialized = true;
      s.t_initialized = t;
      // standstill: the first estimate is taken once; tracking starts with the next sample.
      s.start_done = params_.mode == ZeroOffset::standstill;
    }
  } else if (!s.start_done) {
    if (s.still) {
      run_mean();  // start: the mean over the whole first still interval
    } else {
      s.start_done = true;
    }
  } else if (params_.mode == ZeroOffset::standstill && s.still && !candidate_open) {
    const double alpha = std::min(1.0, dt / params_.time_constant);
    const double step_max = params_.max_rate * dt;
    bool moved = false;
    for (std::size_t i = 0; i < n; ++i) {
      const double e = tau_ext[i] - s.bias[i];
      if (!(std::abs(e) < params_.gate * c1_[i])) continue;
      const double d = std::clamp(e * alpha, -step_max, step_max);
      s.bias[i] += d;
      moved = moved || d != 0.0;
    }
    if (moved) ++s.tracked;
  }
  for (std::size_t i = 0; i < n; ++i) out_[i] = tau_ext[i] - s.bias[i];
  return out;
}

}  // namespace dteach::recognizer
