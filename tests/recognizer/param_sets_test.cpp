// recognizer.locked / recognizer.force_free sections (param_sets.hpp): overrides applied over
// the base map, errors located, the writer round-trips, a file without sections unchanged.
#include "dteach/recognizer/param_sets.hpp"

#include <gtest/gtest.h>

#include <functional>
#include <string>

#include "dteach/core/error.hpp"
#include "dteach/recognizer/params_io.hpp"

namespace dteach::recognizer {
namespace {

std::string error_of(const std::string& text) {
  try {
    (void)parse_param_sets(text, "file 'x.yaml'");
  } catch (const InputError& e) {
    return e.what();
  }
  return "<ok>";
}

TEST(ParamSets, WithoutSectionsBothSetsAreTheBaseMap) {
  const std::string text = "recognizer:\n  c1: [3, 2]\n  a: 0.8\n";
  const ParamSets s = parse_param_sets(text, "mem");
  EXPECT_EQ(s.locked, parse_params(text, "mem"));
  EXPECT_EQ(s.force_free, s.locked);
  EXPECT_FALSE(s.per_state());
  // The writer of a file without per-state sets is the single-set writer, byte for byte.
  EXPECT_EQ(to_yaml(s, "c"), to_yaml(s.locked, "c"));
}

TEST(ParamSets, EachSectionOverridesOnlyItsKeys) {
  const ParamSets s = parse_param_sets(
      "recognizer:\n"
      "  c1: [3, 2]\n"
      "  a: 0.8\n"
      "  e_f: 0.4\n"
      "  force_free:\n"
      "    a: 0.5\n"
      "    e_v: 0.2\n"
      "  locked:\n"
      "    c1: [4, 5]\n",
      "mem");
  // Expected by hand: each state = Table 2 defaults < base map < its section.
  Params locked;
  locked.c1 = {4, 5};
  locked.a = 0.8;
  locked.e_f = 0.4;
  Params free;
  free.c1 = {3, 2};
  free.a = 0.5;
  free.e_f = 0.4;
  free.e_v = 0.2;
  EXPECT_EQ(s.locked, locked);
  EXPECT_EQ(s.force_free, free);
  EXPECT_TRUE(s.per_state());
}

TEST(ParamSets, TheBaseReaderIgnoresTheSections) {
  // recognize / identify read the base map only: the sections must not change it.
  const Params p = parse_params("recognizer:\n  a: 0.7\n  force_free: {a: 0.3}\n", "mem");
  Params want;
  want.a = 0.7;
  EXPECT_EQ(p, want);
}

TEST(ParamSets, WriterRoundTripsBothSets) {
  ParamSets s;
  s.locked.c1 = {2.546407343179531, 0.3113089543558473};
  s.locked.a = 0.46457384472411173;
  s.force_free = s.locked;
  s.force_free.a = 0.1 + 0.2;  // not a short decimal: needs the shortest round-trip text
  s.force_free.e_v = 1.25;
  const std::string y = to_yaml(s, "two\nlines");
  EXPECT_EQ(parse_param_sets(y, "mem"), s);
  EXPECT_EQ(parse_params(y, "mem"), s.locked);
  EXPECT_NE(y.find("\n  force_free:"), std::string::npos);
  EXPECT_NE(y.find("\n    a: 0.30000000000000004"), std::string::npos);
}

TEST(ParamSets, WriterRoundTripsDecayKeysOfEitherSet) {
  // The force-free section overrides the base map (the locked set): where the locked set uses the
  // decay keys and the force-free one keeps their defaults, the section must still state them
  // (left out, the force-free set read back in decay mode, or was refused for a_min > a).
  // Two sets of two joints, the same until `change` makes them differ; read back as written.
  const auto round_trips = [](const std::function<void(ParamSets&)>& change) {
    ParamSets s;
    s.locked.c1 = {3, 2};
    s.force_free = s.locked;
    change(s);
    EXPECT_EQ(parse_param_sets(to_yaml(s), "mem"), s) << to_yaml(s);
  };
  round_trips([](ParamSets& s) {
    s.locked.c2_mode = C2Mode::decay;
    s.locked.a_min = 0.2;
    s.locked.tau_r = 0.05;
  });
  // Only a_min non-default in the locked set, force-free a below the locked a_min.
  round_trips([](ParamSets& s) {
    s.locked.a_min = 0.33;
    s.force_free.a = 0.26;
  });
  // The other way round: the force-free set in decay mode, the locked one constant.
  round_trips([](ParamSets& s) { s.force_free.c2_mode = C2Mode::decay; });
}

TEST(ParamSets, ErrorsNameTheSectionKeyAndPlace) {
  EXPECT_EQ(error_of("recognizer:\n  force_free:\n    b: 1\n"),
            "file 'x.yaml', line 3, column 8: recognizer.force_free.b: unknown key (expected c1, "
            "a, t1, t2, s, e_v, e_f, dip, c2_mode, a_min, tau_r)");
  EXPECT_EQ(error_of("recognizer:\n  locked:\n    a: zero\n"),
            "file 'x.yaml', line 3, column 8: recognizer.locked.a: 'zero' is not a number");
  EXPECT_EQ(error_of("recognizer:\n  locked: 3\n"),
            "file 'x.yaml', line 2, column 11: recognizer.locked: must be a map of parameters "
            "overriding the base 'recognizer:' map for that state (e.g. {a: 0.8})");
  EXPECT_EQ(error_of("recognizer:\n  force_free:\n    c1: [1, x]\n"),
            "file 'x.yaml', line 3, column 13: recognizer.force_free.c1[2]: 'x' is not a number");
  // A section inside a section is an unknown key of the section.
  EXPECT_NE(error_of("recognizer:\n  locked:\n    force_free: {a: 1}\n")
                .find("recognizer.locked.force_free: unknown key"),
            std::string::npos);
  // The merged set is validated and located at its section: t1 0.5 >= the base's t2 0.3.
  const std::string bad = error_of("recognizer:\n  t2: 0.3\n  force_free:\n    t1: 0.5\n");
  EXPECT_EQ(bad.rfind("file 'x.yaml', line 4, column 5: recognizer.force_free: ", 0), 0u) << bad;
  EXPECT_NE(bad.find("t1 = 0.5"), std::string::npos) << bad;
  // One robot: the sets' c1 lists have the base's joint count.
  EXPECT_NE(error_of("recognizer:\n  c1: [1, 2, 3]\n  locked:\n    c1: [1, 2]\n")
                .find("recognizer.locked.c1 has 2 joints: must have as many as recognizer.c1 (3)"),
            std::string::npos);
  // The base map's unknown-key message now lists the sections too.
  EXPECT_EQ(error_of("recognizer:\n  force_fre: {}\n"),
            "file 'x.yaml', line 2, column 14: recognizer.force_fre: unknown key (expected c1, a, "
            "t1, t2, s, e_v, e_f, dip, c2_mode, a_min, tau_r, locked, force_free)");
}

TEST(ParamSets, ValidateRefusesSetsOfDifferentRobots) {
  ParamSets s;
  s.force_free.c1 = {1, 2};
  EXPECT_THROW(s.validate(), ConfigError);
  s.force_free.c1 = s.locked.c1;
  EXPECT_NO_THROW(s.validate());
}

}  // namespace
}  // namespace dteach::recognizer
