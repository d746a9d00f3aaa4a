// Signal generator options as YAML: exact round trips, nested and dotted keys, located errors.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "dteach/sim/signals.hpp"
#include "signals_fixture.hpp"

namespace dteach::sim {
namespace {

using log::BehaviorState;
using log::Index;
using log::JointLog;
using log::LabelKind;
using namespace signals_fixture;

TEST(Options, YamlRoundTripsExactly) {
  SignalOptions o;
  o.seed = 18446744073709551615ULL;
  o.jitter = 0.1 + 0.2;  // not a short decimal: needs the shortest round-trip form
  o.tap.interval.shape = IntervalShape::normal;
  o.noise.tau_std = {0.05};
  o.motion.home_pose = {};
  o.write_tau_ext_true = true;
  o.events.push.count = 4;
  EXPECT_EQ(options_from_yaml(to_yaml(o)), o);
  EXPECT_EQ(options_from_yaml(to_yaml(o, true)), o);
  EXPECT_EQ(to_yaml(o, true).find('\n'), std::string::npos);
}

TEST(Options, YamlNestedAndDottedKeysAgree) {
  const SignalOptions a = options_from_yaml(
      "seed: 5\ntap:\n  duration_s: [0.02, 0.05]\n  interval:\n    shape: normal\n"
      "noise:\n  tau_std: 0.01\nevents:\n  push: {count: 2}\n");
  const SignalOptions b = options_from_yaml(
      "{seed: 5, tap.duration_s: [0.02, 0.05], tap.interval.shape: normal, noise.tau_std: [0.01],"
      " events.push.count: 2}");
  EXPECT_EQ(a, b);
  EXPECT_EQ(a.seed, 5u);
  EXPECT_EQ(a.tap.duration_s, (Range{0.02, 0.05}));
  EXPECT_EQ(a.tap.interval.shape, IntervalShape::normal);
  EXPECT_EQ(a.noise.tau_std, std::vector<double>{0.01});
  EXPECT_EQ(a.events.push.count, 2);
  EXPECT_EQ(a.logs, SignalOptions{}.logs);  // untouched keys keep the base
}

TEST(Options, YamlErrorsNameTheKey) {
  auto msg = [](const std::string& text) {
    return error_of([&] { (void)options_from_yaml(text, {}, "test.yaml"); });
  };
  EXPECT_NE(msg("tap:\n  durration_s: [1, 2]\n").find("key 'tap.durration_s': unknown option"),
            std::string::npos);
  EXPECT_NE(msg("logs: many\n").find("key 'logs': expected an integer, got 'many'"),
            std::string::npos);
  EXPECT_NE(msg("tap.duration_s: 0.02\n").find("key 'tap.duration_s': expected [lo, hi]"),
            std::string::npos);
  EXPECT_NE(msg("tap: 3\n").find("key 'tap': expected a map"), std::string::npos);
  EXPECT_NE(msg("tap.interval.shape: poisson\n").find("expected uniform or normal"),
            std::string::npos);
  EXPECT_NE(msg("- 1\n- 2\n").find("test.yaml"), std::string::npos);
  EXPECT_NE(msg("seed: [\n").find("not valid YAML"), std::string::npos);
  // Located at the entry's value: the YAML layer keeps keys as text (dteach/core/yaml.hpp).
  EXPECT_NE(msg("logs: 2\nbogus: 1\n").find("test.yaml, line 2, column 8"), std::string::npos);
}

}  // namespace
}  // namespace dteach::sim
