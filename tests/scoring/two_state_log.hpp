// The hand-built two-state log that the per-state tests of scoring share (score_sets_test,
// recognize_sets_test): their expected figures are reasoned from this one pattern.
#pragma once

#include <utility>

#include "dteach/log/io.hpp"

namespace dteach::scoring::test {

/// Locked until 2 s, force-free in [2, 5) s, locked after; 6 s, 2 joints, 100 Hz. On joint 1 at
/// t0 = 1 s and 3 s: 5 Nm, then 3.5 Nm 0.2 s later (each tap peak/2, peak, peak/2 around its
/// tick). With c1 = 2 Nm: a = 0.99 (c2 = 4.95) rejects the pattern second_peak_too_small at
/// t0 + 0.3; a = 0.5 (c2 = 2.5) recognizes it at t0 + 0.21 (the sample after the second peak).
/// No labels.
inline log::JointLog two_state_log(bool with_state) {
  using log::Channel;
  log::JointLog lg;
  lg.meta.name = "sets";
  lg.meta.dof = 2;
  lg.meta.nominal_rate_hz = 100.0;
  lg.layout.dof = 2;
  lg.layout.set_channel(Channel::tau_ext, true);
  lg.layout.has_state = with_state;
  const log::Index n = 601;
  lg.samples.resize(lg.layout, n);
  for (log::Index i = 0; i < n; ++i) {
    lg.samples.t[i] = 0.01 * static_cast<double>(i);
    for (Channel c : {Channel::q, Channel::dq, Channel::tau_ext}) lg.samples[c].row(i).setZero();
    if (with_state) {
      const bool free = i >= 200 && i < 500;
      lg.samples.state[i] =
          static_cast<int>(free ? log::BehaviorState::force_free : log::BehaviorState::locked);
    }
  }
  for (log::Index k : {100, 300}) {
    for (auto [tick, peak] : {std::pair{k, 5.0}, std::pair{k + 20, 3.5}}) {
      lg.samples[Channel::tau_ext](tick - 1, 0) = peak / 2;
      lg.samples[Channel::tau_ext](tick, 0) = peak;
      lg.samples[Channel::tau_ext](tick + 1, 0) = peak / 2;
    }
  }
  return lg;
}

}  // namespace dteach::scoring::test
