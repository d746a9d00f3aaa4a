// The second-threshold rule of a tuning prior (libs/tuning tune_prior.hpp), which `dteach tune`
// and `dteach.tune` share.
#include "dteach/tuning/tune_prior.hpp"

#include <gtest/gtest.h>

#include <optional>
#include <span>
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

const SecondThresholdNames kCli{"--tau-r", "--transmission", "--c2-mode decay"};
const SecondThresholdNames kPython{"tau_r", "transmission", "c2_mode='decay'"};

std::string refusal(std::span<recognizer::Params* const> priors, const SecondThresholdOptions& o,
                    const SecondThresholdNames& names) {
  try {
    set_second_thresholds(priors, o, names, [] { return 0.2; });
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(TunePrior, TauRAndTransmissionTogetherAreRefusedInTheCallersWords) {
  recognizer::Params p;
  recognizer::Params* priors[] = {&p};
  const SecondThresholdOptions both{"decay", 0.05, true};
  EXPECT_EQ(refusal(priors, both, kCli),
            "tune --tau-r and --transmission: give one (--transmission only computes tau_r, "
            "which --tau-r gives)");
  EXPECT_EQ(refusal(priors, both, kPython),
            "tune tau_r and transmission: give one (transmission only computes tau_r, which "
            "tau_r gives)");
  // Refused before any prior is touched.
  EXPECT_EQ(p.c2_mode, recognizer::Params{}.c2_mode);
}

TEST(TunePrior, TauROrTransmissionNeedADecayPrior) {
  recognizer::Params p;
  ASSERT_NE(p.c2_mode, recognizer::C2Mode::decay);
  recognizer::Params* priors[] = {&p};
  EXPECT_EQ(refusal(priors, {"", 0.05, false}, kCli),
            "tune --tau-r / --transmission: only with --c2-mode decay (or a decay prior)");
  EXPECT_EQ(refusal(priors, {"constant", std::nullopt, true}, kPython),
            "tune tau_r / transmission: only with c2_mode='decay' (or a decay prior)");
  // A prior already in decay mode takes tau_r without a mode given.
  recognizer::Params d;
  d.c2_mode = recognizer::C2Mode::decay;
  recognizer::Params* decay[] = {&d};
  EXPECT_EQ(refusal(decay, {"", 0.05, false}, kCli), "");
  EXPECT_EQ(d.tau_r, 0.05);
}

TEST(TunePrior, EveryPriorTakesTheModeAndTauR) {
  recognizer::Params locked, force_free;
  recognizer::Params* priors[] = {&locked, &force_free};
  int calls = 0;
  set_second_thresholds(priors, {"decay", std::nullopt, true}, kCli, [&] { ++calls; return 0.2; });
  EXPECT_EQ(locked.c2_mode, recognizer::C2Mode::decay);
  EXPECT_EQ(force_free.c2_mode, recognizer::C2Mode::decay);
  EXPECT_EQ(locked.tau_r, 0.2);
  EXPECT_EQ(force_free.tau_r, 0.2);
  EXPECT_EQ(calls, 2);
  // A given tau_r wins and the transmission is never read.
  set_second_thresholds(priors, {"decay", 0.07, false}, kCli, [&] { ++calls; return 0.2; });
  EXPECT_EQ(locked.tau_r, 0.07);
  EXPECT_EQ(force_free.tau_r, 0.07);
  EXPECT_EQ(calls, 2);
  // With the second prior not in decay mode the check still applies to it.
  recognizer::Params constant;
  recognizer::Params* mixed[] = {&locked, &constant};
  EXPECT_NE(refusal(mixed, {"", 0.05, false}, kPython).find("only with c2_mode='decay'"),
            std::string::npos);
  // No tau_r or transmission: a constant-mode prior is left as it is.
  recognizer::Params q;
  const recognizer::Params before = q;
  recognizer::Params* one[] = {&q};
  set_second_thresholds(one, {"", std::nullopt, false}, kCli, [&] { ++calls; return 0.2; });
  EXPECT_EQ(q.tau_r, before.tau_r);
  EXPECT_EQ(calls, 2);
}

}  // namespace
}  // namespace dteach::tuning
