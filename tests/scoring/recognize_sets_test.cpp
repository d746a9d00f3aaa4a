// scoring::recognize_by_state: one pass per set, each candidate from the set of the state it began
// in. A hand-built 100 Hz log of a 2-joint arm with the same tap pattern once while locked and
// once in force-free; the expected events are reasoned below, not taken from the function.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <span>
#include <string>

#include "dteach/log/io.hpp"
#include "two_state_log.hpp"
#include "dteach/scoring/recognize.hpp"
#include "dteach/scoring/recognize_sets.hpp"

namespace dteach::scoring {
namespace {

using log::BehaviorState;
using log::Channel;

using test::two_state_log;

recognizer::Params with_a(double a) {
  recognizer::Params p;
  p.c1 = {2, 2};
  p.a = a;
  return p;
}

TEST(RecognizeSets, EachCandidateComesFromTheSetOfItsState) {
  // Locked a = 0.99, force-free a = 0.5: the locked pattern (began 0.99 s) is rejected, the
  // force-free one (began 2.99 s) recognized at 3.21 s; each set's other outcome is dropped.
  const StateRun run = recognize_by_state(two_state_log(true), {with_a(0.99), with_a(0.5)});
  EXPECT_TRUE(run.per_state);
  ASSERT_EQ(run.result.events.size(), 2u);
  const recognizer::Event& lk = run.result.events[0];
  const recognizer::Event& ff = run.result.events[1];
  EXPECT_FALSE(lk.recognized);
  EXPECT_EQ(lk.reason, recognizer::Reason::second_peak_too_small);
  EXPECT_NEAR(lk.t_start, 0.99, 1e-12);
  EXPECT_DOUBLE_EQ(lk.c2, 0.99 * 5.0);
  EXPECT_TRUE(ff.recognized);
  EXPECT_NEAR(ff.t_start, 2.99, 1e-12);
  EXPECT_NEAR(ff.t_decided, 3.21, 1e-12);
  EXPECT_DOUBLE_EQ(ff.c2, 0.5 * 5.0);
  EXPECT_EQ(run.result.samples, 601);
  // The timeline is the state channel: locked, force_free from 2 s, locked from 5 s.
  ASSERT_EQ(run.timeline.runs().size(), 3u);
  EXPECT_EQ(run.timeline.runs()[1].state, BehaviorState::force_free);
  EXPECT_DOUBLE_EQ(run.timeline.runs()[1].t_start, 2.0);
}

TEST(RecognizeSets, TheStreamedFileGivesTheInMemoryEvents) {
  namespace fs = std::filesystem;
  const fs::path dir =
      fs::temp_directory_path() / ("dteach_recognize_sets_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path file = dir / "sets.h5";
  const log::JointLog lg = two_state_log(true);
  log::write_hdf5(file, std::span<const log::JointLog>(&lg, 1));
  const recognizer::ParamSets sets{with_a(0.99), with_a(0.5)};
  const log::LogRef ref{file, "sets", log::Format::hdf5};
  auto reader = log::open_log(ref);
  int reopened = 0;
  // Blocks of 7 rows: the state timeline is built across block boundaries.
  const StateRun streamed = recognize_by_state(
      *reader, [&] { ++reopened; return log::open_log(ref); }, sets, 7);
  const StateRun memory = recognize_by_state(lg, sets);
  EXPECT_EQ(reopened, 1);
  ASSERT_EQ(streamed.result.events.size(), memory.result.events.size());
  for (std::size_t i = 0; i < memory.result.events.size(); ++i) {
    const auto& a = streamed.result.events[i];
    const auto& b = memory.result.events[i];
    EXPECT_EQ(a.recognized, b.recognized);
    EXPECT_EQ(a.t_start, b.t_start);
    EXPECT_EQ(a.t_decided, b.t_decided);
    EXPECT_EQ(a.c2, b.c2);
  }
  EXPECT_EQ(streamed.timeline.runs(), memory.timeline.runs());
  fs::remove_all(dir);
}

TEST(RecognizeSets, OneSetOrNoStateChannelIsOnePassWithTheLockedSet) {
  const auto same_as_locked = [](const StateRun& run, const log::JointLog& lg, double a) {
    const recognizer::Result one = recognize(lg, with_a(a));
    ASSERT_EQ(run.result.events.size(), one.events.size());
    for (std::size_t i = 0; i < one.events.size(); ++i) {
      EXPECT_EQ(run.result.events[i].recognized, one.events[i].recognized);
      EXPECT_EQ(run.result.events[i].t_decided, one.events[i].t_decided);
    }
  };
  // No state channel: both patterns meet the locked a = 0.99, both rejected.
  const log::JointLog plain = two_state_log(false);
  const StateRun no_state = recognize_by_state(plain, {with_a(0.99), with_a(0.5)});
  EXPECT_FALSE(no_state.per_state);
  EXPECT_TRUE(no_state.timeline.empty());
  ASSERT_EQ(no_state.result.events.size(), 2u);
  EXPECT_FALSE(no_state.result.events[0].recognized);
  EXPECT_FALSE(no_state.result.events[1].recognized);
  same_as_locked(no_state, plain, 0.99);
  // Equal sets on a log with states: one pass (the reopen is never called).
  const log::JointLog with_state = two_state_log(true);
  auto reader = log::open_memory_log(with_state);
  const StateRun one = recognize_by_state(
      *reader, []() -> std::unique_ptr<log::LogReader> { throw std::logic_error("reopened"); },
      recognizer::same_sets(with_a(0.5)));
  EXPECT_FALSE(one.per_state);
  same_as_locked(one, with_state, 0.5);
}

TEST(RecognizeSets, MergeKeepsTimeOrderLockedFirstAtEqualTimes) {
  StateTimeline tl;
  tl.add(0.0, BehaviorState::locked);
  tl.add(1.0, BehaviorState::force_free);
  recognizer::Event a, b, c, d;
  a.t_start = 0.5;  a.t_decided = 2.0;  // began locked: kept from the locked run
  b.t_start = 1.5;  b.t_decided = 1.6;  // began force-free: dropped from the locked run
  c.t_start = 1.2;  c.t_decided = 2.0;  // began force-free: kept from the free run
  d.t_start = 0.2;  d.t_decided = 0.3;  // began locked: dropped from the free run
  const auto out = merge_by_state({a, b}, {d, c}, tl);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].t_start, 0.5);  // equal t_decided: the locked one first
  EXPECT_EQ(out[1].t_start, 1.2);
}

}  // namespace
}  // namespace dteach::scoring
