// Per-state scoring (ScoreOptions::force_free): each candidate taken from the set of the state
// it began in. A hand-built 100 Hz log of a 2-joint arm with the same tap pattern once while
// locked and once in force-free; expected counts reasoned below.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "dteach/log/io.hpp"
#include "dteach/scoring/scoring.hpp"

namespace dteach::scoring {
namespace {

using log::BehaviorState;
using log::Channel;

log::Label double_tap(double t0, double t1) {
  log::Label l;
  l.kind = log::LabelKind::double_tap;
  l.t_start = t0;
  l.t_end = t1;
  l.joint = 1;
  return l;
}

/// Locked until 2 s, force-free in [2, 5) s, locked after; 6 s. On joint 1 at t0 = 1 s and 3 s
/// the pattern 5 Nm, then 3.5 Nm 0.2 s later (each tap peak/2, peak, peak/2 around its tick).
/// With c1 = 2 Nm: a = 0.99 (c2 = 4.95) rejects it second_peak_too_small at t0 + 0.3; a = 0.5
/// (c2 = 2.5) recognizes it at t0 + 0.21 (the sample after the second peak).
log::JointLog two_state_log(bool with_state) {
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
          static_cast<int>(free ? BehaviorState::force_free : BehaviorState::locked);
    }
  }
  for (log::Index k : {100, 300}) {
    for (auto [tick, peak] : {std::pair{k, 5.0}, std::pair{k + 20, 3.5}}) {
      lg.samples[Channel::tau_ext](tick - 1, 0) = peak / 2;
      lg.samples[Channel::tau_ext](tick, 0) = peak;
      lg.samples[Channel::tau_ext](tick + 1, 0) = peak / 2;
    }
  }
  lg.labels = {double_tap(0.99, 1.22), double_tap(2.99, 3.22)};
  return lg;
}

recognizer::Params with_a(double a) {
  recognizer::Params p;
  p.c1 = {2, 2};
  p.a = a;
  return p;
}

ScoreOptions per_state(double free_a) {
  ScoreOptions o;
  o.force_free = with_a(free_a);
  return o;
}

TEST(ScoreSets, EachStateIsScoredWithItsSet) {
  // Locked set a = 0.99: the locked pattern (began 0.99 s, locked) is its FN,
  // second_peak_too_small. Force-free set a = 0.5: the force-free pattern (began 2.99 s) is a TP
  // decided at 3.21 s. The other set's outcome of each pattern is dropped: 2 candidates.
  const LogScore s = score_log(two_state_log(true), "", with_a(0.99), per_state(0.5));
  EXPECT_EQ(s.candidates, 2);
  EXPECT_EQ(s.total.tp, 1);
  EXPECT_EQ(s.total.fp, 0);
  EXPECT_EQ(s.total.fn, 1);
  EXPECT_EQ(s.total.fn_by_reason.at("second_peak_too_small"), 1);
  const Tally& lk = s.by_state.at("locked");
  const Tally& ff = s.by_state.at("force_free");
  EXPECT_EQ(lk.tp_labels + lk.fn, 1);
  EXPECT_EQ(lk.fn, 1);
  EXPECT_EQ(ff.tp, 1);
  EXPECT_EQ(ff.tp_labels, 1);
  EXPECT_EQ(ff.fn, 0);
  ASSERT_EQ(s.total.latencies_s.size(), 1u);
  EXPECT_NEAR(s.total.latencies_s[0], 3.21 - 3.22, 1e-9);  // t_d - label t_end
}

TEST(ScoreSets, OneSetForBothStatesIsTheSingleSetScore) {
  // Without a different force-free set both patterns meet a = 0.99: two FNs, as without sets.
  const LogScore one = score_log(two_state_log(true), "", with_a(0.99), ScoreOptions{});
  const LogScore same = score_log(two_state_log(true), "", with_a(0.99), per_state(0.99));
  EXPECT_EQ(one.total.fn, 2);
  EXPECT_EQ(same.total.fn, one.total.fn);
  EXPECT_EQ(same.candidates, one.candidates);
  // And a = 0.5 everywhere recognizes both.
  EXPECT_EQ(score_log(two_state_log(true), "", with_a(0.5), ScoreOptions{}).total.tp, 2);
}

TEST(ScoreSets, ALogWithoutStateUsesTheLockedSet) {
  const LogScore s = score_log(two_state_log(false), "", with_a(0.99), per_state(0.5));
  EXPECT_FALSE(s.has_state);
  EXPECT_EQ(s.total.tp, 0);
  EXPECT_EQ(s.total.fn, 2);
}

TEST(ScoreSets, TheReportsNameBothSets) {
  namespace fs = std::filesystem;
  const fs::path dir =
      fs::temp_directory_path() / ("dteach_score_sets_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path file = dir / "sets.h5";
  const log::JointLog lg = two_state_log(true);
  log::write_hdf5(file, std::span<const log::JointLog>(&lg, 1));
  const fs::path paths[] = {file};
  // The streamed file gives the in-memory figures (the second pass reopens the file).
  const ScoreSummary sum = score(paths, with_a(0.99), per_state(0.5));
  EXPECT_EQ(sum.total.tp, 1);
  EXPECT_EQ(sum.total.fn, 1);
  EXPECT_EQ(sum.by_state.at("force_free").tp, 1);
  EXPECT_TRUE(sum.per_state());
  const std::string full = sum.full_report();
  EXPECT_NE(full.find("params (force_free, candidates that began in it): c1 2,2 Nm, a 0.5,"),
            std::string::npos)
      << full;
  const auto json = nlohmann::json::parse(sum.to_json());
  EXPECT_EQ(json.at("params_force_free").at("a"), 0.5);
  EXPECT_EQ(json.at("params").at("a"), 0.99);
  // Without per-state sets neither appears.
  const ScoreSummary plain = score(paths, with_a(0.99), ScoreOptions{});
  EXPECT_EQ(plain.to_json().find("params_force_free"), std::string::npos);
  EXPECT_NE(plain.full_report().find("params: c1 2,2 Nm"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace dteach::scoring
