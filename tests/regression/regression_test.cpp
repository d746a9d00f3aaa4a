// Regression gate: every calibration listed in datasets/baselines.yaml is scored on its dataset,
// and the test fails when F1 drops more than kF1Slack below the committed baseline or false
// activations per hour rise above it. Improvements pass; commit the new figures to lock them in.
// The `realistic:` section does the same on the realistic CI dataset (datasets/ci-real), each
// entry with the standstill offset removal it is scored with (`zero_offset`).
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
  std::string zero_offset = "none";  ///< offset removal before the recognizer (realistic data)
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

/// Parses the list `section` of baselines.yaml strictly: a typo in a key must not silently
/// disable a check. `optional_keys` may be absent.
std::vector<Baseline> load_baselines(const std::string& section = "baselines",
                                     const std::set<std::string>& optional_keys = {}) {
  const YAML::Node root = YAML::LoadFile(kBaselines.string());
  const YAML::Node list = root[section];
  if (!list || !list.IsSequence() || list.size() == 0) {
    throw std::runtime_error(kBaselines.string() + ": expected a non-empty '" + section +
                             ":' list");
  }
  const std::set<std::string> required = {"calibration", "dataset", "f1", "fp_per_hour", "fp"};
  std::vector<Baseline> out;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const YAML::Node e = list[i];
    const std::string where =
        kBaselines.string() + ": " + section + " entry " + std::to_string(i + 1);
    if (!e.IsMap()) throw std::runtime_error(where + ": expected a map");
    for (const auto& kv : e) {
      const auto key = kv.first.as<std::string>();
      if (required.count(key) == 0 && optional_keys.count(key) == 0)
        throw std::runtime_error(where + ": unknown key '" + key + "'");
    }
    for (const auto& key : required) {
      if (!e[key]) throw std::runtime_error(where + ": missing key '" + key + "'");
    }
    Baseline b;
    b.calibration = e["calibration"].as<std::string>();
    b.dataset = e["dataset"].as<std::string>();
    b.f1 = e["f1"].as<double>();
    b.fp_per_hour = e["fp_per_hour"].as<double>();
    b.fp = e["fp"].as<long long>();
    if (e["zero_offset"]) b.zero_offset = e["zero_offset"].as<std::string>();
    if (!(b.f1 >= 0.0 && b.f1 <= 1.0) || !(b.fp_per_hour >= 0.0) || b.fp < 0) {
      throw std::runtime_error(where + ": f1 must be in [0, 1], fp_per_hour and fp >= 0");
    }
    out.push_back(b);
  }
  return out;
}

/// Scores every baseline and fails on each regression.
void check(const std::vector<Baseline>& baselines) {
  for (const Baseline& b : baselines) {
    SCOPED_TRACE(b.calibration + " on " + b.dataset + " (zero offset " + b.zero_offset + ")");
    const fs::path calibration = kSourceDir / b.calibration;
    const fs::path dataset = kSourceDir / b.dataset;
    ASSERT_TRUE(fs::exists(calibration)) << "missing calibration file " << calibration;
    ASSERT_TRUE(fs::exists(dataset)) << "missing dataset " << dataset;

    const dteach::recognizer::Params params = dteach::recognizer::load_params(calibration);
    const std::vector<fs::path> paths{dataset};
    dteach::scoring::ScoreOptions so;
    so.offset.mode = dteach::recognizer::parse_zero_offset(b.zero_offset, "zero_offset");
    const dteach::scoring::ScoreSummary s = dteach::scoring::score(paths, params, so);
    const Measured m{s.total.f1(), s.total.fp_per_hour(), s.total.fp};
    std::cout << "[ baseline ] " << b.calibration << " on " << b.dataset << " (zero offset "
              << b.zero_offset << "): F1 " << dteach::scoring::format_number(m.f1)
              << " (baseline " << dteach::scoring::format_number(b.f1) << "), FP/h "
              << dteach::scoring::format_number(m.fp_per_hour) << " (baseline "
              << dteach::scoring::format_number(b.fp_per_hour) << "), FP " << m.fp << " (baseline "
              << b.fp << ")\n"
              << "             " << s.brief_report() << "\n";
    for (const std::string& r : regressions(m, b)) ADD_FAILURE() << "regression: " << r;
  }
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
  check(baselines);
}

TEST(RegressionGate, RealisticCalibrationsMeetBaselines) {
  std::vector<Baseline> baselines;
  ASSERT_NO_THROW(baselines = load_baselines("realistic", {"zero_offset"}))
      << "cannot read the realistic section of " << kBaselines;
  check(baselines);
}

}  // namespace
