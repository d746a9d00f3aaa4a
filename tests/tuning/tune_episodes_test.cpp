// Episodes and the surrogate on a hand-built log whose numbers are computed by hand below.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "dteach/core/error.hpp"
#include "dteach/recognizer/recognizer.hpp"
#include "dteach/scoring/recognize.hpp"
#include "dteach/tuning/tune.hpp"
#include "dteach/tuning/tune_episodes.hpp"
#include "tune_surrogate.hpp"

namespace dteach::tuning {
namespace {

constexpr int kTap = 100;  // sample of the first peak (t = 1.00 s)

/// 2 joints, 100 Hz, 4 s. Joint 1: a triangular tap peaking at 6 Nm at sample 100 (3 Nm on each
/// side), a second one peaking at `second` Nm 20 samples later (t_v = 0.2 s); joint 2 silent.
/// dq = 0.01 rad/s on joint 1 throughout. One double_tap label over both taps.
log::JointLog two_taps(double second) {
  log::JointLog l;
  l.meta.name = "hand";
  l.meta.dof = 2;
  l.meta.nominal_rate_hz = 100;
  l.layout.dof = 2;
  l.layout.set_channel(log::Channel::tau_ext, true);
  l.layout.has_state = true;
  l.samples.resize(l.layout, 401);
  for (log::Index k = 0; k < 401; ++k) {
    l.samples.t[k] = 0.01 * static_cast<double>(k);
    l.samples[log::Channel::q].row(k).setZero();
    l.samples[log::Channel::dq](k, 0) = 0.01;
    l.samples[log::Channel::dq](k, 1) = 0.0;
    l.samples[log::Channel::tau_ext].row(k).setZero();
    l.samples.state[k] = static_cast<int>(log::BehaviorState::locked);
  }
  auto& f = l.samples[log::Channel::tau_ext];
  f(kTap - 1, 0) = 3;
  f(kTap, 0) = 6;
  f(kTap + 1, 0) = 3;
  f(kTap + 19, 0) = second / 2;
  f(kTap + 20, 0) = second;
  f(kTap + 21, 0) = second / 2;
  l.labels.push_back({log::LabelKind::double_tap, 0.95, 1.3, 1});
  return l;
}

EpisodeOptions hand_options() {
  EpisodeOptions o;
  o.c1_floor = {0.5, 0.25};
  o.horizon_s = 0.5;
  return o;
}

TEST(TuneEpisodes, DefaultOptionsAreValid) { EXPECT_NO_THROW(EpisodeOptions{}.validate()); }

TEST(TuneEpisodes, HandBuiltDoubleTapGivesOnePositiveEpisodeWithItsNumbers) {
  const std::vector<log::JointLog> logs = {two_taps(4.2)};
  const EpisodeSet set = extract_episodes(logs, hand_options());
  // The first tap's excursion ends at 1.02 s and the floor is quiet for s = 0.1 s by 1.12 s (R8),
  // so the second tap (1.20 s) is an episode of its own, negative (its label is claimed): the
  // candidate of a recognizer that rejected the first tap early (moving, loaded, too early).
  ASSERT_EQ(set.episodes.size(), 2U);
  EXPECT_FALSE(set.episodes[1].positive);
  EXPECT_EQ(set.episodes[1].kind, "double_tap");
  EXPECT_DOUBLE_EQ(set.episodes[1].t_p1, 1.20);
  EXPECT_DOUBLE_EQ(set.episodes[1].p1[0], 4.2);
  EXPECT_EQ(set.double_taps, 1);
  EXPECT_EQ(set.unreachable, 0);
  const Episode& e = set.episodes[0];
  EXPECT_TRUE(e.positive);
  EXPECT_TRUE(e.locked);
  EXPECT_EQ(e.kind, "double_tap");
  EXPECT_DOUBLE_EQ(e.t_start, 0.99);  // first sample over the 0.5 Nm floor (3 Nm)
  EXPECT_DOUBLE_EQ(e.t_p1, 1.00);
  EXPECT_DOUBLE_EQ(e.p1[0], 6.0);
  EXPECT_DOUBLE_EQ(e.p1[1], 0.0);
  // Ten 0.01 s intervals at ||dq|| = 0.01 rad/s: 0.001 rad = 0.0572958 deg; no force before.
  EXPECT_NEAR(e.int_v, 0.001 * 180.0 / std::numbers::pi, 1e-12);
  EXPECT_EQ(e.int_f, 0.0);
  ASSERT_EQ(e.spikes[0].size(), 1U);
  EXPECT_NEAR(e.spikes[0][0].t_v, 0.2, 1e-12);
  EXPECT_DOUBLE_EQ(e.spikes[0][0].peak, 4.2);
  EXPECT_DOUBLE_EQ(e.spikes[0][0].valley, 0.0);
  EXPECT_TRUE(e.spikes[1].empty());
}

/// A single tap at 1.00 s, then 0.5 s later a double tap (1.50 s and 1.70 s, t_v = 0.2 s):
/// 6 Nm triangles on joint 1 as in two_taps(), labels single_tap [0.95, 1.1] and double_tap
/// [1.45, 1.8].
log::JointLog single_then_double() {
  log::JointLog l = two_taps(0.0);
  auto& f = l.samples[log::Channel::tau_ext];
  f.setZero();
  for (int at : {100, 150, 170}) {
    f(at - 1, 0) = 3;
    f(at, 0) = 6;
    f(at + 1, 0) = 3;
  }
  l.labels.clear();
  l.labels.push_back({log::LabelKind::single_tap, 0.95, 1.1, 1});
  l.labels.push_back({log::LabelKind::double_tap, 1.45, 1.8, 1});
  return l;
}

/// With t2 fixed at 0.3 s the real recognizer (c1 = 2 Nm, a = 0.6) times the single tap out at
/// 1.30 s, is quiet for s by then (R8) and recognizes the double tap at 1.50 s. Both candidates
/// must be episodes, whatever the horizon: the tuner's old scan jumped to t_p1 + horizon
/// (1.00 + 1.05 s with the full t2 box) and called the double tap unreachable.
TEST(TuneEpisodes, ASingleTapDoesNotSwallowADoubleTapHalfASecondLater) {
  const std::vector<log::JointLog> logs = {single_then_double()};
  recognizer::Params p;
  p.c1 = {2, 1};
  p.a = 0.6;
  const recognizer::Result r = scoring::recognize(logs[0], p);
  ASSERT_EQ(r.events.size(), 2U);
  EXPECT_FALSE(r.events[0].recognized);
  EXPECT_DOUBLE_EQ(r.events[0].t_p1, 1.00);
  EXPECT_TRUE(r.events[1].recognized);
  EXPECT_DOUBLE_EQ(r.events[1].t_p1, 1.50);
  for (double horizon : {0.35, 1.05}) {
    EpisodeOptions o = hand_options();
    o.horizon_s = horizon;
    const EpisodeSet set = extract_episodes(logs, o);
    EXPECT_EQ(set.unreachable, 0) << horizon;
    for (const recognizer::Event& ev : r.events) {
      const auto it = std::find_if(set.episodes.begin(), set.episodes.end(),
                                   [&](const Episode& e) { return e.t_p1 == ev.t_p1; });
      ASSERT_NE(it, set.episodes.end()) << "no episode at the recognizer's candidate " << ev.t_p1;
      EXPECT_EQ(it->positive, ev.recognized) << ev.t_p1;
      EXPECT_EQ(it->kind, ev.recognized ? "double_tap" : "single_tap");
    }
    // The single tap's episode still sees the double tap's peaks inside its horizon (overlap):
    // 0.5 s and 0.7 s after it, when the horizon reaches them.
    EXPECT_EQ(set.episodes[0].spikes[0].size(), horizon > 0.7 ? 2U : 0U) << horizon;
  }
}

TEST(TuneEpisodes, SilentLogHasNoEpisodeAndItsDoubleTapIsUnreachable) {
  log::JointLog l = two_taps(4.2);
  l.samples[log::Channel::tau_ext].setZero();
  const std::vector<log::JointLog> logs = {l};
  const EpisodeSet set = extract_episodes(logs, hand_options());
  EXPECT_TRUE(set.episodes.empty());
  EXPECT_EQ(set.unreachable, 1);
  EXPECT_EQ(set.positives(), 0);
}

TEST(TuneEpisodes, RefusesAFloorOfTheWrongSize) {
  EpisodeOptions o = hand_options();
  o.c1_floor = {1, 1, 1};
  const std::vector<log::JointLog> logs = {two_taps(4.2)};
  EXPECT_THROW((void)extract_episodes(logs, o), ConfigError);
}

/// At a low temperature the surrogate's decision is the real recognizer's, on both sides of each
/// threshold (a: c2 = a * 6 against p2 = 4.2; e_v against 0.0573 deg; t2 against t_v = 0.2 s;
/// c1 against p1 = 6).
TEST(TuneSurrogate, LowTemperatureAgreesWithTheRecognizer) {
  const std::vector<log::JointLog> logs = {two_taps(4.2)};
  const EpisodeSet set = extract_episodes(logs, hand_options());
  ASSERT_EQ(set.episodes.size(), 2U);
  TuneOptions to;
  to.prior.c1 = {2, 1};
  const Space space = make_space(to, 2);
  struct Case {
    double a, e_v, t2, c1;
  };
  const Case cases[] = {{0.6, 0.5, 0.3, 2}, {0.8, 0.5, 0.3, 2},  {0.6, 0.05, 0.3, 2},
                        {0.6, 0.5, 0.15, 2}, {0.6, 0.5, 0.3, 7}, {0.65, 0.1, 0.25, 5}};
  for (const Case& c : cases) {
    recognizer::Params p;
    p.c1 = {c.c1, 1};
    p.a = c.a;
    p.e_v = c.e_v;
    p.t2 = c.t2;
    const recognizer::Result r = scoring::recognize(logs[0], p);
    const bool exact = !r.events.empty() && r.events[0].recognized;
    const double soft = detail::accept_probability(set.episodes[0], space.to_x(p), 2, 0.01, 1.0);
    EXPECT_EQ(exact, soft > 0.5) << "a " << c.a << " e_v " << c.e_v << " t2 " << c.t2 << " c1 " << c.c1;
    EXPECT_TRUE(soft < 0.01 || soft > 0.99) << soft;
  }
}

}  // namespace
}  // namespace dteach::tuning
