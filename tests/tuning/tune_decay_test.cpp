// c2_mode decay in the tuner: the extra coordinate log(a_min / a), and the surrogate's decision
// against the real recognizer's on a hand-built double tap (numbers computed by hand below).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "dteach/core/error.hpp"
#include "dteach/recognizer/recognizer.hpp"
#include "dteach/scoring/recognize.hpp"
#include "dteach/tuning/tune.hpp"
#include "dteach/tuning/tune_episodes.hpp"
#include "tune_surrogate.hpp"

namespace dteach::tuning {
namespace {

/// 2 joints, 100 Hz, 4 s. Joint 1: a triangular tap peaking at 6 Nm at t = 1.00 s and one
/// peaking at 3 Nm at 1.20 s (t_v = 0.2 s, half the first); joint 2 silent; one double_tap label.
log::JointLog weak_second_tap() {
  log::JointLog l;
  l.meta.name = "hand";
  l.meta.dof = 2;
  l.meta.nominal_rate_hz = 100;
  l.layout.dof = 2;
  l.layout.set_channel(log::Channel::tau_ext, true);
  l.samples.resize(l.layout, 401);
  for (log::Index k = 0; k < 401; ++k) {
    l.samples.t[k] = 0.01 * static_cast<double>(k);
    l.samples[log::Channel::q].row(k).setZero();
    l.samples[log::Channel::dq].row(k).setZero();
    l.samples[log::Channel::tau_ext].row(k).setZero();
  }
  auto& f = l.samples[log::Channel::tau_ext];
  f(99, 0) = 3;
  f(100, 0) = 6;
  f(101, 0) = 3;
  f(119, 0) = 1.5;
  f(120, 0) = 3;
  f(121, 0) = 1.5;
  l.labels.push_back({log::LabelKind::double_tap, 0.95, 1.3, 1});
  return l;
}

TuneOptions decay_options() {
  TuneOptions o;
  o.prior.c1 = {2, 1};
  o.prior.c2_mode = recognizer::C2Mode::decay;
  o.prior.a = 0.9;
  o.prior.a_min = 0.45;
  o.prior.tau_r = 0.1;
  return o;
}

TEST(TuneDecay, SpaceHasTheFloorAsARatioOfA) {
  const TuneOptions o = decay_options();
  const Space space = make_space(o, 2);
  ASSERT_EQ(space.size(), 8);  // log c1 (2), log a, t1, t2, log e_v, log e_f, log(a_min / a)
  EXPECT_EQ(space.name(7), "a_min/a");
  EXPECT_DOUBLE_EQ(space.origin[7], std::log(0.5));
  EXPECT_DOUBLE_EQ(space.lower[7], std::log(0.05));
  EXPECT_DOUBLE_EQ(space.upper[7], 0.0);
  std::vector<double> x = space.origin;
  x[2] = std::log(0.8);  // a = 0.8
  x[7] = 0.0;            // a_min / a = 1: the floor is a itself, never above it
  const recognizer::Params p = space.to_params(x, o.prior);
  EXPECT_EQ(p.a_min, p.a);
  EXPECT_NO_THROW(p.validate(2));
  EXPECT_EQ(p.tau_r, 0.1);  // held
  // The constant rule's Space is as before.
  EXPECT_EQ(make_space(TuneOptions{}, 7).size(), 12);
  // 16 joints in decay mode would need a 22nd Jet width: refused unless one is fixed.
  TuneOptions wide;
  wide.prior.c1.assign(16, 1.0);
  wide.prior.c2_mode = recognizer::C2Mode::decay;
  EXPECT_THROW((void)make_space(wide, 16), ConfigError);
  wide.fixed = parse_fixed("t1");
  EXPECT_EQ(make_space(wide, 16).free_count(), 21);
}

/// At T = 0.01 the surrogate's decision is the recognizer's on both sides of the decay rule.
/// p1 = 6 Nm, p2 = 3 Nm at t_v = 0.2 s, c1 = 2 Nm (dip = 1: the second peak must also pass 2 Nm):
///   a 0.9, tau 0.1, a_min 0.45: c2 = 6 max(0.45, 0.9 e^-2 = 0.122) = 2.70 < 3   accepted
///   a 0.9, tau 0.1, a_min 0.55: c2 = 6 * 0.55 = 3.30 > 3                         rejected
///   a 0.9, tau 0.5, a_min 0.2:  c2 = 6 * 0.9 e^-0.4 = 6 * 0.6033 = 3.62 > 3       rejected
///   a 0.9, tau 0.2, a_min 0.2:  c2 = 6 * 0.9 e^-1 = 6 * 0.3311 = 1.99 -> 2 < 3   accepted
///   constant a 0.6:             c2 = 3.6 > 3                                      rejected
TEST(TuneDecay, LowTemperatureAgreesWithTheRecognizer) {
  const std::vector<log::JointLog> logs = {weak_second_tap()};
  EpisodeOptions eo;
  eo.c1_floor = {0.5, 0.25};
  eo.horizon_s = 0.5;
  const EpisodeSet set = extract_episodes(logs, eo);
  ASSERT_FALSE(set.episodes.empty());
  ASSERT_TRUE(set.episodes[0].positive);
  struct Case {
    double a, a_min, tau_r;
    bool want;
  };
  const Case cases[] = {{0.9, 0.45, 0.1, true},
                        {0.9, 0.55, 0.1, false},
                        {0.9, 0.2, 0.5, false},
                        {0.9, 0.2, 0.2, true}};
  const Space space = make_space(decay_options(), 2);
  for (const Case& c : cases) {
    recognizer::Params p = decay_options().prior;
    p.a = c.a;
    p.a_min = c.a_min;
    p.tau_r = c.tau_r;
    const recognizer::Result r = scoring::recognize(logs[0], p);
    const bool exact = !r.events.empty() && r.events[0].recognized;
    EXPECT_EQ(exact, c.want) << "a_min " << c.a_min << " tau_r " << c.tau_r;
    const double soft =
        detail::accept_probability(set.episodes[0], space.to_x(p), 2, 0.01, 1.0, c.tau_r);
    EXPECT_EQ(soft > 0.5, c.want) << "a_min " << c.a_min << " tau_r " << c.tau_r << ": " << soft;
    EXPECT_TRUE(soft < 0.02 || soft > 0.98) << soft;
  }
  TuneOptions constant;
  constant.prior.c1 = {2, 1};
  constant.prior.a = 0.6;
  const Space cs = make_space(constant, 2);
  const double soft =
      detail::accept_probability(set.episodes[0], cs.to_x(constant.prior), 2, 0.01, 1.0);
  EXPECT_LT(soft, 0.02);
  EXPECT_TRUE(scoring::recognize(logs[0], constant.prior).events.at(0).reason ==
              recognizer::Reason::second_peak_too_small);
}

}  // namespace
}  // namespace dteach::tuning
