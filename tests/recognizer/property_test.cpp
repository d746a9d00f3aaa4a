// Properties over random signals: no crash, every candidate ends in exactly one outcome, and the
// event stream does not depend on how the log is cut into blocks.
#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "dteach/recognizer/recognizer.hpp"
#include "dteach/scoring/recognize.hpp"
#include "signal.hpp"

namespace dteach::recognizer {
namespace {

using test::Signal;

Signal random_signal(std::uint64_t seed, double duration = 30.0) {
  std::mt19937_64 rng(seed);
  auto u = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  Signal s;
  double t = 0.0;
  const bool jitter = seed % 2 == 1;
  while (t < duration) {
    s.t.push_back(t);
    t += jitter ? 0.002 + 0.012 * u() : 0.01;
  }
  s.dq.assign(s.t.size(), std::vector<double>(7, 0.0));
  s.f.assign(s.t.size(), std::vector<double>(7, 0.0));
  for (int k = 0; k < 60; ++k) {
    const int j = static_cast<int>(rng() % 7);
    const double tp = duration * u();
    const double amp = 12.0 * u();
    switch (rng() % 4) {
      case 0:
        s.tap(j, tp, amp, 0.015 + 0.045 * u());
        break;
      case 1:
        s.tap(j, tp, amp);
        s.tap(j, tp + 0.05 + 0.3 * u(), amp * (0.5 + 0.7 * u()));
        break;
      case 2:
        s.resonance(j, tp, amp, 8 + 17 * u(), 0.05 + 0.15 * u());
        break;
      default:
        break;
    }
  }
  for (size_t i = 0; i < s.t.size(); ++i) {
    for (int j = 0; j < 7; ++j) {
      s.f[i][static_cast<size_t>(j)] += 0.05 * (u() - 0.5);
      s.dq[i][static_cast<size_t>(j)] = (s.t[i] > 10 && s.t[i] < 15) ? 0.3 * std::sin(s.t[i]) : 0.0;
    }
  }
  return s;
}

bool same(const Event& a, const Event& b) {
  // Bitwise on every double (NaN == NaN here), field by field.
  const double* da[] = {&a.t_start, &a.t_p1, &a.p1,        &a.ratio, &a.c2,   &a.t_p2,
                        &a.p2,      &a.t_v,  &a.t_decided, &a.int_v, &a.int_f};
  const double* db[] = {&b.t_start, &b.t_p1, &b.p1,        &b.ratio, &b.c2,   &b.t_p2,
                        &b.p2,      &b.t_v,  &b.t_decided, &b.int_v, &b.int_f};
  for (size_t i = 0; i < std::size(da); ++i) {
    if (std::memcmp(da[i], db[i], sizeof(double)) != 0) return false;
  }
  return a.recognized == b.recognized && a.reason == b.reason && a.joint == b.joint;
}

TEST(Property, EveryCandidateEndsInExactlyOneOutcome) {
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const Signal s = random_signal(seed);
    Recognizer r(Params{}, 7);
    size_t started = 0;
    size_t outcomes = 0;
    for (size_t i = 0; i < s.t.size(); ++i) {
      const Phase before = r.state().phase;
      const auto e = r.step({s.t[i], s.dq[i], s.f[i]});
      if (before == Phase::idle && r.state().phase == Phase::first_peak) ++started;
      if (e) {
        ++outcomes;
        EXPECT_EQ(e->recognized, e->reason == Reason::none);
        EXPECT_GE(e->joint, 0);
        EXPECT_LT(e->joint, 7);
        EXPECT_GT(e->ratio, 1.0);
        EXPECT_GE(e->t_decided, e->t_p1);
        EXPECT_GE(e->t_p1, e->t_start);
        if (e->recognized) {
          EXPECT_GT(e->t_v, 0.1);
          EXPECT_LT(e->t_v, 0.3);
          EXPECT_GT(e->p2, e->c2);
        }
      }
    }
    const Phase end = r.state().phase;
    const size_t pending = (end == Phase::idle || end == Phase::holdoff) ? 0 : 1;
    EXPECT_EQ(started, outcomes + pending) << "seed " << seed;
    EXPECT_GT(outcomes, 10u) << "seed " << seed << ": the signal should exercise the recognizer";
  }
}

TEST(Property, AnyBlockSizeGivesIdenticalEvents) {
  for (std::uint64_t seed : {3u, 4u}) {
    const log::JointLog l = random_signal(seed).to_log();
    const auto whole = scoring::recognize(l, Params{}).events;
    ASSERT_FALSE(whole.empty());
    for (log::Index block : {1, 7, 100, 4096, 1 << 20}) {
      auto reader = log::open_memory_log(l);
      const auto ev = scoring::recognize(*reader, Params{}, block).events;
      ASSERT_EQ(ev.size(), whole.size()) << "block " << block;
      for (size_t i = 0; i < ev.size(); ++i)
        EXPECT_TRUE(same(ev[i], whole[i])) << block << " " << i;
    }
  }
}

TEST(Property, DoubleTapAcrossABlockBoundary) {
  Signal s = Signal::uniform(3.0, 0.01);
  s.tap(3, 1.00, 10.0);
  s.tap(3, 1.20, 10.0);
  const log::JointLog l = s.to_log();
  // Boundaries between the taps (row 110), at the second peak (row 120) and right after it.
  for (log::Index block : {110, 120, 121}) {
    auto reader = log::open_memory_log(l);
    const auto ev = scoring::recognize(*reader, Params{}, block).events;
    ASSERT_EQ(ev.size(), 1u) << block;
    EXPECT_TRUE(ev[0].recognized);
    EXPECT_NEAR(ev[0].t_v, 0.2, 1e-12);
  }
}

TEST(Property, ResetGivesTheSameRunAgain) {
  const Signal s = random_signal(9, 10.0);
  Recognizer r(Params{}, 7);
  std::vector<Event> first, second;
  for (size_t i = 0; i < s.t.size(); ++i)
    if (auto e = r.step({s.t[i], s.dq[i], s.f[i]})) first.push_back(*e);
  r.reset();
  for (size_t i = 0; i < s.t.size(); ++i)
    if (auto e = r.step({s.t[i], s.dq[i], s.f[i]})) second.push_back(*e);
  ASSERT_EQ(first.size(), second.size());
  for (size_t i = 0; i < first.size(); ++i) EXPECT_TRUE(same(first[i], second[i]));
}

}  // namespace
}  // namespace dteach::recognizer
