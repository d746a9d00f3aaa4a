// Per-state scoring (ScoreOptions::force_free): each candidate taken from the set of the state
// it began in. A hand-built 100 Hz log of a 2-joint arm with the same tap pattern once while
// locked and once in force-free; expected counts reasoned below.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "dteach/log/io.hpp"
#include "two_state_log.hpp"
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

/// two_state_log (two_state_log.hpp) with a double_tap label around each pattern.
log::JointLog two_state_log(bool with_state) {
  log::JointLog lg = test::two_state_log(with_state);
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
