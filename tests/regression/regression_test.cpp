// Regression gate: every calibration listed in datasets/baselines.yaml is scored on its dataset,
// and the test fails when F1 drops more than kF1Slack below the committed baseline or false
// activations per hour rise above it. Improvements pass; commit the new figures to lock them in.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "dteach/recognizer/params_io.hpp"
#include "dteach/scoring/scoring.hpp"

namespace {

namespace fs = std::filesystem;

/// F1 may fall this much below the baseline: absorbs last-digit differences from compilers and
/// libm, while a real regression (one more FN or FP on a dataset of a few hundred taps) exceeds it.
constexpr double kF1Slack = 0.005;
/// FP/h is a ratio of integers over a fixed duration: only rounding slack, no tolerance.
constexpr double kFpPerHourSlack = 1e-9;

struct Baseline {
  std::string calibration;  ///< relative to the source tree
  std::string dataset;      ///< relative to the source tree
  double f1 = 0.0;
  double fp_per_hour = 0.0;
  long long fp = 0;
};

struct Measured {
  double f1 = 0.0;
  double fp_per_hour = 0.0;
  long long fp = 0;
};

/// Why `m` regresses against `b`; empty when it does not.
std::vector<std::string> regressions(const Measured& m, const Baseline& b) {
  std::vector<std::string> out;
  if (!(m.f1 >= b.f1 - kF1Slack)) {
    out.push_back("F1 " + dteach::scoring::format_number(m.f1) + " < baseline " +
                  dteach::scoring::format_number(b.f1) + " - " +
                  dteach::scoring::format_number(kF1Slack));
  }
  if (!(m.fp_per_hour <= b.fp_per_hour + kFpPerHourSlack)) {
    out.push_back("FP/h " + dteach::scoring::format_number(m.fp_per_hour) + " (" +
                  std::to_string(m.fp) + " FP) > baseline " +
                  dteach::scoring::format_number(b.fp_per_hour) + " (" + std::to_string(b.fp) +
                  " FP)");
  }
  return out;
}

const fs::path kSourceDir = DTEACH_SOURCE_DIR;
const fs::path kBaselines = kSourceDir / "datasets" / "baselines.yaml";

/// Parses baselines.yaml strictly: a typo in a key must not silently disable a check.
std::vector<Baseline> load_baselines() {
  const YAML::Node root = YAML::LoadFile(kBaselines.string());
  const YAML::Node list = root["baselines"];
  if (!list || !list.IsSequence() || list.size() == 0) {
    throw std::runtime_error(kBaselines.string() + ": expected a non-empty 'baselines:' list");
  }
  const std::set<std::string> known = {"calibration", "dataset", "f1", "fp_per_hour", "fp"};
  std::vector<Baseline> out;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const YAML::Node e = list[i];
    const std::string where = kBaselines.string() + ": baseline " + std::to_string(i + 1);
    if (!e.IsMap()) throw std::runtime_error(where + ": expected a map");
    for (const auto& kv : e) {
      const auto key = kv.first.as<std::string>();
      if (known.count(key) == 0) throw std::runtime_error(where + ": unknown key '" + key + "'");
    }
    for (const auto& key : known) {
      if (!e[key]) throw std::runtime_error(where + ": missing key '" + key + "'");
    }
    Baseline b;
    b.calibration = e["calibration"].as<std::string>();
    b.dataset = e["dataset"].as<std::string>();
    b.f1 = e["f1"].as<double>();
    b.fp_per_hour = e["fp_per_hour"].as<double>();
    b.fp = e["fp"].as<long long>();
    if (!(b.f1 >= 0.0 && b.f1 <= 1.0) || !(b.fp_per_hour >= 0.0) || b.fp < 0) {
      throw std::runtime_error(where + ": f1 must be in [0, 1], fp_per_hour and fp >= 0");
    }
    out.push_back(b);
  }
  return out;
}

TEST(RegressionGate, ComparatorBoundaries) {
  Baseline b;
  b.f1 = 0.9;
  b.fp_per_hour = 2.0;
  b.fp = 4;
  EXPECT_TRUE(regressions({0.9, 2.0, 4}, b).empty());
  EXPECT_TRUE(regressions({0.8951, 2.0, 4}, b).empty());     // within the slack
  EXPECT_TRUE(regressions({0.99, 1.0, 2}, b).empty());       // improvements pass
  EXPECT_EQ(regressions({0.8949, 2.0, 4}, b).size(), 1u);    // F1 beyond the slack
  EXPECT_EQ(regressions({0.9, 2.0 + 1e-6, 4}, b).size(), 1u);  // any FP/h increase
  EXPECT_EQ(regressions({0.9, 2.5, 5}, b).size(), 1u);
  EXPECT_EQ(regressions({0.5, 3.0, 6}, b).size(), 2u);
  EXPECT_EQ(regressions({std::nan(""), 2.0, 4}, b).size(), 1u);  // NaN never passes
}

TEST(RegressionGate, CalibrationsMeetBaselines) {
  std::vector<Baseline> baselines;
  ASSERT_NO_THROW(baselines = load_baselines()) << "cannot read " << kBaselines;
  for (const Baseline& b : baselines) {
    SCOPED_TRACE(b.calibration + " on " + b.dataset);
    const fs::path calibration = kSourceDir / b.calibration;
    const fs::path dataset = kSourceDir / b.dataset;
    ASSERT_TRUE(fs::exists(calibration)) << "missing calibration file " << calibration;
    ASSERT_TRUE(fs::exists(dataset)) << "missing dataset " << dataset;

    const dteach::recognizer::Params params = dteach::recognizer::load_params(calibration);
    const std::vector<fs::path> paths{dataset};
    const dteach::scoring::ScoreSummary s =
        dteach::scoring::score(paths, params, dteach::scoring::ScoreOptions{});
    const Measured m{s.total.f1(), s.total.fp_per_hour(), s.total.fp};
    std::cout << "[ baseline ] " << b.calibration << " on " << b.dataset << ": F1 "
              << dteach::scoring::format_number(m.f1) << " (baseline "
              << dteach::scoring::format_number(b.f1) << "), FP/h "
              << dteach::scoring::format_number(m.fp_per_hour) << " (baseline "
              << dteach::scoring::format_number(b.fp_per_hour) << "), FP " << m.fp << " (baseline "
              << b.fp << ")\n"
              << "             " << s.brief_report() << "\n";
    for (const std::string& r : regressions(m, b)) ADD_FAILURE() << "regression: " << r;
  }
}

}  // namespace
