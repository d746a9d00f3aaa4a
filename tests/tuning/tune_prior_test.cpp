// The second-threshold rule of a tuning prior (libs/tuning tune_prior.hpp), which `dteach tune`
// and `dteach.tune` share.
#include "dteach/tuning/tune_prior.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "dteach/core/error.hpp"

namespace dteach::tuning {
namespace {

TEST(TunePrior, TauRIsTheSlowestJointsEnvelope) {
  // zeta = D / (2 sqrt(K B)): 10 / (2 sqrt(500)) = 0.22 and 20 / (2 sqrt(600)) = 0.41, both
  // ring; envelopes 2 B / D = 2 * 0.5 / 10 = 0.1 s and 2 * 0.3 / 20 = 0.03 s.
  const std::vector<Transmission> joints = {{"j1", 2000.0, 20.0, 0.3}, {"j2", 1000.0, 10.0, 0.5}};
  EXPECT_DOUBLE_EQ(transmission_tau_r(joints, "file 'cal.yaml'"), 0.1);
}

TEST(TunePrior, AJointThatDoesNotRingIsNamed) {
  // zeta = 100 / (2 sqrt(1000 * 0.5)) = 2.2 >= 1.
  const std::vector<Transmission> joints = {{"j1", 1000.0, 10.0, 0.5}, {"wrist", 1000.0, 100.0, 0.5}};
  try {
    (void)transmission_tau_r(joints, "file 'cal.yaml'");
    FAIL() << "an overdamped joint was accepted";
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("joint 'wrist' of file 'cal.yaml': "), std::string::npos) << m;
    EXPECT_NE(m.find("does not ring"), std::string::npos) << m;
  }
}

TEST(TunePrior, DecayModeTakesTauRAndClampsTheFloorToA) {
  recognizer::Params p;
  p.a = 0.6;
  p.a_min = 0.9;  // a constant-mode prior's floor may lie above a
  int calls = 0;
  EXPECT_TRUE(set_second_threshold(p, "decay", [&] { ++calls; return 0.05; }));
  EXPECT_EQ(p.c2_mode, recognizer::C2Mode::decay);
  EXPECT_EQ(p.tau_r, 0.05);
  EXPECT_EQ(p.a_min, 0.6);
  EXPECT_EQ(calls, 1);
  // Constant mode: tau_r is never asked for (it may read a file), the prior is left as it is.
  recognizer::Params q;
  const recognizer::Params before = q;
  EXPECT_FALSE(set_second_threshold(q, "constant", [&] { ++calls; return 1.0; }));
  EXPECT_FALSE(set_second_threshold(q, "", [&] { ++calls; return 1.0; }));
  EXPECT_EQ(calls, 1);
  EXPECT_EQ(q.tau_r, before.tau_r);
  EXPECT_EQ(q.a_min, before.a_min);
  EXPECT_THROW(set_second_threshold(q, "exponential", [] { return 1.0; }), ConfigError);
}

}  // namespace
}  // namespace dteach::tuning
