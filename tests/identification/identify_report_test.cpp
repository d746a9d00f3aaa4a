// The reports of an identification (identify_report.hpp) on a hand-made summary: terminal text,
// JSON, the identified calibration file with the initial file's other sections, and the
// recognizer's `a` read from an initial file.
#include "dteach/identification/identify_report.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

#include "dteach/core/error.hpp"
#include "dteach/core/yaml.hpp"
#include "dteach/model/model.hpp"
#include "dteach/recognizer/params_io.hpp"

namespace dteach::identification {
namespace {

// A summary as Identify() fills it, with values chosen so the expected text is easy to write.
IdentifySummary summary() {
  IdentifySummary s;
  s.status = IdentifySummary::Status::converged;
  s.message = "every problem converged";
  s.calibration = model::RobotModel::panda().calibration();
  s.calibration.source = "identified for the test";
  s.warnings = {"first warning", "second warning"};
  s.samples = 1234;
  s.rate_hz = 1000.0;
  s.parameters = {{"panda_joint1.stiffness", 6000.0, 7000.0, 12.5},
                  {"panda_joint1.damping", 10.0, 11.55, std::numeric_limits<double>::quiet_NaN()}};
  s.elasticity_done = true;
  ElasticityResult e;
  e.joint = "panda_joint1";
  e.stiffness = 7000.0;
  e.damping = 11.55;
  e.attenuation = 0.5;
  e.periods = 4;
  e.attenuation_model = 0.4;
  s.elasticity = {e};
  s.recognizer_a = 0.99;
  s.a_safe = true;
  return s;
}

// Two joints: initial tau_J RMS (0.3, 0.4), identified (0.003, 0.004): overall sqrt(0.125) =
// 0.35355 -> 0.0035355, 99 % lower; tau_ext (0.3, 0.4) -> (0.03, 0.04).
HoldoutReport holdout() {
  HoldoutReport h;
  h.initial.samples = h.identified.samples = 500;
  h.initial.tau_rms = Eigen::Vector2d(0.3, 0.4);
  h.identified.tau_rms = Eigen::Vector2d(0.003, 0.004);
  h.initial.tau_ext_rms = Eigen::Vector2d(0.3, 0.4);
  h.identified.tau_ext_rms = Eigen::Vector2d(0.03, 0.04);
  return h;
}

TEST(IdentifyReport, BriefTextListsWarningsElasticityAndTheVerdictOnA) {
  const IdentifySummary s = summary();
  const std::string expected = s.brief_report() + "\n" +
                               "warning: first warning\n"
                               "warning: second warning\n"
                               "  panda_joint1: K 7000.0 Nm/rad, D 11.550 Nm s/rad, ringing ratio "
                               "per period 0.500 (model 0.400)\n"
                               "recognizer a = 0.990: safe (exceeds every measured ringing ratio)\n";
  EXPECT_EQ(report_text(s, false), expected);
  IdentifySummary unsafe = s;
  unsafe.a_safe = false;
  EXPECT_NE(report_text(unsafe, false)
                .find("recognizer a = 0.990: NOT safe (a measured ringing ratio reaches it: raise a)"),
            std::string::npos);
  // The full text is the summary's own full report.
  EXPECT_EQ(report_text(s, true), s.full_report());
}

TEST(IdentifyReport, HoldoutTableFollowsTheReport) {
  const IdentifySummary s = summary();
  const HoldoutReport h = holdout();
  EXPECT_NEAR(h.improvement_percent(), 99.0, 1e-9);
  const std::string expected =
      s.full_report() +
      "held-out (500 contact-free samples), per joint RMS [Nm], initial -> identified:\n"
      "  joint   tau_J residual        tau_ext (momentum observer)\n"
      "  1       0.3000 -> 0.0030      0.3000 -> 0.0300\n"
      "  2       0.4000 -> 0.0040      0.4000 -> 0.0400\n"
      "  all     0.3536 -> 0.0035      0.3536 -> 0.0354  (tau_J residual 99.0 % lower)\n";
  EXPECT_EQ(report_text(s, true, &h), expected);
  // With a motor side, its overall RMS before -> after.
  HoldoutReport m = h;
  m.initial.motor_rms = Eigen::Vector2d(0.5, 0.5);
  m.identified.motor_rms = Eigen::Vector2d(0.005, 0.005);
  EXPECT_NE(report_text(s, true, &m)
                .find("  motor side (tau_m - tau_J - B ddtheta - tau_f), all joints: 0.5000 -> "
                      "0.0050\n"),
            std::string::npos);
}

TEST(IdentifyReport, JsonHoldsTheSummaryAndTheHoldout) {
  IdentifySummary s = summary();
  s.status = IdentifySummary::Status::no_convergence;
  s.tau_rms_initial = Eigen::Vector2d(1.0, 2.0);
  const HoldoutReport h = holdout();
  const std::string text = report_json(s, &h);
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n');
  const nlohmann::json j = nlohmann::json::parse(text);
  EXPECT_EQ(j["status"], "no_convergence");
  EXPECT_EQ(j["samples"], 1234);
  EXPECT_EQ(j["warnings"].size(), 2u);
  EXPECT_EQ(j["train"]["tau_rms_initial"], nlohmann::json::array({1.0, 2.0}));
  ASSERT_EQ(j["parameters"].size(), 2u);
  EXPECT_EQ(j["parameters"][0]["name"], "panda_joint1.stiffness");
  EXPECT_EQ(j["parameters"][0]["stddev"], 12.5);
  EXPECT_TRUE(j["parameters"][1]["stddev"].is_null());  // NaN: not available
  EXPECT_TRUE(j["base_parameters"].empty());
  s.base_parameters.push_back({"panda_link1.Izz", "panda_link1.Izz + 0.5 panda_link2.m", 1.0,
                               2.0, std::numeric_limits<double>::quiet_NaN()});
  const nlohmann::json b = nlohmann::json::parse(report_json(s));
  ASSERT_EQ(b["base_parameters"].size(), 1u);
  EXPECT_EQ(b["base_parameters"][0]["combination"], "panda_link1.Izz + 0.5 panda_link2.m");
  EXPECT_EQ(b["base_parameters"][0]["value"], 2.0);
  EXPECT_TRUE(b["base_parameters"][0]["stddev"].is_null());
  s.base_parameters.clear();
  EXPECT_EQ(j["elasticity"][0]["periods"], 4);
  EXPECT_EQ(j["recognizer_a"], 0.99);
  EXPECT_EQ(j["a_safe"], true);
  EXPECT_EQ(j["holdout"]["samples"], 500);
  EXPECT_NEAR(j["holdout"]["improvement_percent"].get<double>(), 99.0, 1e-9);
  EXPECT_EQ(j["holdout"]["tau_rms_identified"], nlohmann::json::array({0.003, 0.004}));
  // Without elasticity and holdout, neither section is present.
  s.elasticity_done = false;
  const nlohmann::json k = nlohmann::json::parse(report_json(s));
  EXPECT_FALSE(k.contains("elasticity"));
  EXPECT_FALSE(k.contains("a_safe"));
  EXPECT_FALSE(k.contains("holdout"));
}

// The header `dteach identify` has always written, then the identified model section.
std::string expected_head(const IdentifySummary& s) {
  return "# Identified by dteach identify (docs/identification.md) from:\n"
         "#   a.h5\n"
         "#   dir/b.h5\n"
         "# starting at init.yaml; " +
         s.brief_report() + "\n" + model::to_yaml(s.calibration);
}

TEST(IdentifyReport, CalibrationOfAModelOnlyFileIsTheModelSection) {
  const IdentifySummary s = summary();
  const std::string init = "# a perturbed start\n" + model::to_yaml(model::RobotModel::panda().calibration());
  EXPECT_EQ(calibration_yaml(s, {{"a.h5", "dir/b.h5"}, "init.yaml", init}), expected_head(s));
}

TEST(IdentifyReport, CalibrationKeepsTheOtherSectionsOfTheInitialFile) {
  const IdentifySummary s = summary();
  const std::string recognizer =
      "recognizer:\n"
      "  c1: [8, 8, 4, 4, 2, 2, 1]  # first-peak threshold per joint [Nm]\n"
      "  a: 0.8\n"
      "  t1: 0.1\n"
      "  t2: 0.3\n";
  const std::string init = "# header comment\ncontroller:\n  kd: [1.5, 2]  # gains\n  name: \"x: y\"\n" +
                           model::to_yaml(model::RobotModel::panda().calibration()) + recognizer +
                           "tuning:\n  seed: 3\n  files:\n    - {path: a.h5, sha256: ab12}\n";
  const std::string out = calibration_yaml(s, {{"a.h5", "dir/b.h5"}, "init.yaml", init});
  const std::string head = expected_head(s);
  ASSERT_EQ(out.substr(0, head.size()), head) << out;
  std::printf("%s", out.substr(head.size()).c_str());
  // The identified model is the one the file loads; the others follow in the file's order with
  // their values; the initial file's comments are not copied.
  EXPECT_EQ(model::to_yaml(model::parse_calibration(out, "out")), model::to_yaml(s.calibration));
  const YAML::Node root = yaml::parse(out, "out");
  const auto entries = yaml::entries(root, "out", "");
  ASSERT_EQ(entries.size(), 4u);
  EXPECT_EQ(entries[0].first, "model");
  EXPECT_EQ(entries[1].first, "controller");
  EXPECT_EQ(entries[2].first, "recognizer");
  EXPECT_EQ(entries[3].first, "tuning");
  EXPECT_EQ(yaml::numbers(entries[1].second["kd"], "out", "controller.kd"),
            (std::vector<double>{1.5, 2.0}));
  EXPECT_EQ(entries[1].second["name"].as<std::string>(), "x: y");
  EXPECT_EQ(entries[3].second["files"][0]["sha256"].as<std::string>(), "ab12");
  const recognizer::Params in = recognizer::parse_params(init, "init");
  const recognizer::Params kept = recognizer::parse_params(out, "out");
  EXPECT_EQ(kept.a, 0.8);
  EXPECT_EQ(kept.c1, in.c1);
  EXPECT_EQ(kept.t1, in.t1);
  EXPECT_EQ(kept.t2, in.t2);
  EXPECT_EQ(out.find("# gains"), std::string::npos);
  EXPECT_EQ(out.find("# header comment"), std::string::npos);
}

TEST(IdentifyReport, CalibrationOfANonMapFileIsRefusedNamingIt) {
  try {
    (void)calibration_yaml(summary(), {{"a.h5"}, "init.yaml", "- model\n- recognizer\n"});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "file 'init.yaml', line 1, column 1: expected a map, found a list");
  }
}

TEST(IdentifyReport, RecognizerAComesFromTheRecognizerSectionOnly) {
  const std::string model = model::to_yaml(model::RobotModel::panda().calibration());
  EXPECT_EQ(recognizer_a_of(model, "f"), 0.0);
  // A comment naming the section is not the section.
  EXPECT_EQ(recognizer_a_of("# recognizer:\n#   a: 0.5\n" + model, "f"), 0.0);
  EXPECT_EQ(recognizer_a_of(model + "recognizer:\n  a: 0.8\n", "f"), 0.8);
  // Flow style, which no line of the file starts with `recognizer:` for.
  EXPECT_EQ(recognizer_a_of("{model: {robot: panda}, recognizer: {a: 0.9}}", "f"), 0.9);
  // The section is read as recognizer parameters: a bad value is named with the file.
  try {
    (void)recognizer_a_of(model + "recognizer:\n  a: high\n", "file 'init.yaml'");
    FAIL();
  } catch (const InputError& e) {
    // The value is on the second line after the model section, at column 6.
    const auto line = std::count(model.begin(), model.end(), '\n') + 2;
    EXPECT_EQ(std::string(e.what()), "file 'init.yaml', line " + std::to_string(line) +
                                         ", column 6: recognizer.a: 'high' is not a number");
  }
}

}  // namespace
}  // namespace dteach::identification
