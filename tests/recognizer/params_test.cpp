#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "dteach/core/error.hpp"
#include "dteach/recognizer/params_io.hpp"
#include "dteach/recognizer/recognizer.hpp"

namespace dteach::recognizer {
namespace {

std::string config_error(const Params& p, int dof = -1) {
  try {
    if (dof < 0)
      p.validate();
    else
      p.validate(dof);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "<valid>";
}

TEST(Params, DefaultsAreTable2AndValid) {
  const Params p;
  EXPECT_EQ(p.c1, (std::vector<double>{8, 8, 4, 4, 2, 2, 1}));
  EXPECT_EQ(p.a, 0.99);
  EXPECT_EQ(p.t1, 0.1);
  EXPECT_EQ(p.t2, 0.3);
  EXPECT_EQ(p.s, 0.1);
  EXPECT_EQ(p.e_v, 0.5);
  EXPECT_EQ(p.e_f, 0.5);
  EXPECT_EQ(config_error(p), "<valid>");
  EXPECT_EQ(config_error(p, 7), "<valid>");
}

TEST(Params, EachViolationNamesFieldValueAndRule) {
  Params p;
  p.t1 = 0.3;
  EXPECT_EQ(config_error(p), "recognizer parameter t1 = 0.3: must be < t2 = 0.3");
  p = {};
  p.t1 = 0.4;
  EXPECT_NE(config_error(p).find("t1 = 0.4"), std::string::npos);
  p = {};
  p.a = 0.0;
  EXPECT_EQ(config_error(p), "recognizer parameter a = 0: must be a finite number > 0");
  p = {};
  p.a = -1;
  EXPECT_NE(config_error(p).find("a = -1"), std::string::npos);
  p = {};
  p.c1[3] = -2;
  EXPECT_EQ(config_error(p), "recognizer parameter c1[4] = -2: must be a finite number > 0");
  p = {};
  p.c1[0] = 0;
  EXPECT_NE(config_error(p).find("c1[1] = 0"), std::string::npos);
  p = {};
  p.s = 0;
  EXPECT_NE(config_error(p).find("s = 0"), std::string::npos);
  p = {};
  p.e_v = -0.1;
  EXPECT_NE(config_error(p).find("e_v = -0.1"), std::string::npos);
  p = {};
  p.e_f = std::nan("");
  EXPECT_NE(config_error(p).find("e_f"), std::string::npos);
  p = {};
  p.dip = 1.5;
  EXPECT_NE(config_error(p).find("dip = 1.5: must be in (0, 1]"), std::string::npos);
  p = {};
  EXPECT_EQ(config_error(p, 6),
            "recognizer parameter c1: has 7 thresholds but the log has 6 joints");
  p.c1.clear();
  EXPECT_NE(config_error(p).find("c1"), std::string::npos);
}

TEST(Params, SetParamParsesOverrides) {
  Params p;
  set_param(p, "a=0.8");
  set_param(p, "c1=1,2,3");
  set_param(p, "t2", "0.35");
  EXPECT_EQ(p.a, 0.8);
  EXPECT_EQ(p.c1, (std::vector<double>{1, 2, 3}));
  EXPECT_EQ(p.t2, 0.35);
  EXPECT_THROW(set_param(p, "b=1"), ConfigError);
  EXPECT_THROW(set_param(p, "a=x"), ConfigError);
  EXPECT_THROW(set_param(p, "a"), ConfigError);
  EXPECT_THROW(set_param(p, "c1=1,,2"), ConfigError);
  EXPECT_THROW(set_param(p, "a=0.8x"), ConfigError);
  set_param(p, "c1= 1, 2.5 ");  // spaces around values, as a quoted shell argument may have
  EXPECT_EQ(p.c1, (std::vector<double>{1, 2.5}));
}

TEST(Params, SetParamMessagesNameTheKeyAndTheText) {
  Params p;
  auto msg = [&](const std::string& assignment) {
    try {
      set_param(p, assignment);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("<ok>");
  };
  EXPECT_EQ(msg("a=0.8x"), "recognizer parameter a: '0.8x' is not a finite number");
  // nan and inf are refused when read, not left for validate() to find.
  EXPECT_EQ(msg("e_f=nan"), "recognizer parameter e_f: 'nan' is not a finite number");
  EXPECT_EQ(msg("c1=1,,2"), "recognizer parameter c1: '' is not a finite number");
  EXPECT_EQ(msg("b=1"),
            "unknown recognizer parameter 'b' (expected one of c1, a, t1, t2, s, e_v, e_f, dip, "
            "c2_mode, a_min, tau_r)");
  EXPECT_EQ(msg("a"),
            "recognizer override 'a': expected key=value, e.g. a=0.8 or c1=8,8,4,4,2,2,1");
  EXPECT_EQ(p, Params{});  // a refused override changes nothing
}

TEST(ParamsIo, ShippedPaperCalibrationIsTable2) {
  const Params p = load_params(std::string(DTEACH_SOURCE_DIR) + "/calibration/paper-dcra.yaml");
  EXPECT_EQ(p, Params{});
}

TEST(ParamsIo, YamlRoundTripIsBitExact) {
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 50; ++trial) {
    Params p;
    auto r = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
    for (auto& c : p.c1) c = 0.1 + 20 * r();
    p.a = 0.1 + r();
    p.t1 = 0.05 + 0.1 * r();
    p.t2 = p.t1 + 0.01 + r();
    p.s = 0.01 + r();
    p.e_v = 0.01 + r();
    p.e_f = 0.01 + r();
    p.dip = 0.1 + 0.9 * r();
    const Params q = parse_params(to_yaml(p, "trial"), "mem");
    ASSERT_EQ(std::memcmp(p.c1.data(), q.c1.data(), p.c1.size() * sizeof(double)), 0);
    ASSERT_EQ(p, q);
  }
}

TEST(ParamsIo, BadFilesNameTheFileAndKey) {
  auto msg = [](const std::string& text) {
    try {
      (void)parse_params(text, "file 'x.yaml'");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("<ok>");
  };
  EXPECT_NE(msg("recognizer:\n  a: zero\n").find("recognizer.a: 'zero' is not a number"),
            std::string::npos);
  EXPECT_EQ(msg("recognizer:\n  b: 1\n"),
            "file 'x.yaml', line 2, column 6: recognizer.b: unknown key (expected c1, a, t1, t2, "
            "s, e_v, e_f, dip, c2_mode, a_min, tau_r, locked, force_free)");
  EXPECT_EQ(msg("recognizer:\n  c1: []\n"),
            "file 'x.yaml', line 2, column 7: recognizer.c1: expected a list of per-joint "
            "thresholds [Nm], found an empty list");
  EXPECT_EQ(msg("recognizer:\n  c1: [1, 2, x]\n"),
            "file 'x.yaml', line 2, column 14: recognizer.c1[3]: 'x' is not a number");
  EXPECT_NE(msg("model: {}\n").find("'recognizer:'"), std::string::npos);
  EXPECT_NE(msg("recognizer:\n  t1: 0.5\n").find("t1 = 0.5"), std::string::npos);
  EXPECT_NE(msg("recognizer: [1, 2\n").find("x.yaml"), std::string::npos);
  EXPECT_NE(msg("recognizer:\n  c1: 5\n").find("recognizer.c1"), std::string::npos);
  // Missing keys keep Table 2; other top-level sections are allowed.
  EXPECT_EQ(msg("meta: {tuned: true}\nrecognizer:\n  a: 0.8\n"), "<ok>");
  EXPECT_THROW((void)load_params("/nonexistent/p.yaml"), InputError);
}

// The provenance section `dteach tune` writes (docs/tuning.md) is read past: only the
// recognizer map decides the parameters, and an unknown key inside it is still an error.
TEST(ParamsIo, TuningProvenanceSectionIsIgnored) {
  const std::string tuned =
      "recognizer:\n  c1: [4, 4, 2, 2, 1, 1, 0.5]\n  a: 0.6\n"
      "tuning:\n  schema: dteach.tune/1\n  command: \"dteach tune datasets/ci -o x.yaml\"\n"
      "  data:\n    - {file: \"datasets/ci/signals.h5\", sha256: 6dde37}\n"
      "  metrics:\n    validation: {before: {f1: 0.4}, after: {f1: 0.9}}\n"
      "  exact_evaluations: 17\n";
  Params want;
  want.c1 = {4, 4, 2, 2, 1, 1, 0.5};
  want.a = 0.6;
  EXPECT_EQ(parse_params(tuned, "tuned"), want);
  EXPECT_THROW((void)parse_params("recognizer:\n  b: 1\ntuning:\n  schema: dteach.tune/1\n", "tuned"),
               InputError);
}

}  // namespace
}  // namespace dteach::recognizer
