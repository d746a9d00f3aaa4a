// Signal generator reports: the brief report's counts and the full report's one line per event.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <string>

#include "dteach/sim/signals.hpp"
#include "signals_fixture.hpp"

namespace dteach::sim {
namespace {

using log::BehaviorState;
using log::Index;
using log::JointLog;
using log::LabelKind;
using namespace signals_fixture;

TEST(Reports, BriefAndFull) {
  SignalOptions o;
  o.seed = 77;
  o.logs = 2;
  const SignalSummary s = sim::GenerateSignals(o);
  const std::string brief = s.brief_report();
  EXPECT_NE(brief.find("seed 77"), std::string::npos);
  EXPECT_NE(brief.find("2 logs"), std::string::npos);
  EXPECT_NE(brief.find("double_tap 12"), std::string::npos) << brief;
  const std::string full = s.full_report();
  std::size_t events = 0;
  for (const auto& t : s.truth) events += t.events.size();
  std::size_t lines = static_cast<std::size_t>(std::count(full.begin(), full.end(), '\n'));
  EXPECT_EQ(lines,
            static_cast<std::size_t>(std::count(brief.begin(), brief.end(), '\n')) + 2 + events);
  EXPECT_NE(full.find("resonance"), std::string::npos);
}

}  // namespace
}  // namespace dteach::sim
