// The validator's messages are the contract every params/options validate() relies on: the
// expected strings below are written out by hand from the documented form
// "<owner> <field> = <value>: <rule>".
#include "dteach/core/validate.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "dteach/core/error.hpp"

namespace dteach {
namespace {

std::string message_of(auto&& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

const double kNan = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

TEST(Validator, PositiveAcceptsAndRefuses) {
  const Validator v("recognizer parameter");
  EXPECT_NO_THROW(v.positive("a", 1e-300));
  EXPECT_EQ(message_of([&] { v.positive("a", 0.0); }),
            "recognizer parameter a = 0: must be a finite number > 0");
  EXPECT_EQ(message_of([&] { v.positive("a", -2.5); }),
            "recognizer parameter a = -2.5: must be a finite number > 0");
  EXPECT_EQ(message_of([&] { v.positive("a", kNan); }),
            "recognizer parameter a = nan: must be a finite number > 0");
  EXPECT_EQ(message_of([&] { v.positive("a", kInf); }),
            "recognizer parameter a = inf: must be a finite number > 0");
}

TEST(Validator, NonNegativeAndFinite) {
  const Validator v("controller parameter");
  EXPECT_NO_THROW(v.non_negative("kd", 0.0));
  EXPECT_EQ(message_of([&] { v.non_negative("kd", -0.1); }),
            "controller parameter kd = -0.1: must be a finite number >= 0");
  EXPECT_NO_THROW(v.finite("x", -1e300));
  EXPECT_EQ(message_of([&] { v.finite("x", -kInf); }), "controller parameter x = -inf: must be finite");
}

TEST(Validator, IntervalsWriteTheirEnds) {
  const Validator v("recognizer parameter");
  EXPECT_NO_THROW(v.in_range("dip", 1.0, above(0.0), at_most(1.0)));
  EXPECT_EQ(message_of([&] { v.in_range("dip", 0.0, above(0.0), at_most(1.0)); }),
            "recognizer parameter dip = 0: must be in (0, 1]");
  EXPECT_EQ(message_of([&] { v.in_range("dip", 1.5, above(0.0), at_most(1.0)); }),
            "recognizer parameter dip = 1.5: must be in (0, 1]");
  EXPECT_EQ(message_of([&] { v.in_range("p", 3.0, at_least(0.0), below(3.0)); }),
            "recognizer parameter p = 3: must be in [0, 3)");
  EXPECT_EQ(message_of([&] { v.in_range("p", 9.0, unbounded(), at_most(2.0)); }),
            "recognizer parameter p = 9: must be a finite number <= 2");
  EXPECT_EQ(message_of([&] { v.in_range("p", kNan, unbounded(), unbounded()); }),
            "recognizer parameter p = nan: must be finite");
}

TEST(Validator, PerJointEntriesAreNumberedFromOne) {
  const Validator v("controller parameter");
  const std::vector<double> k{1.0, 2.0, -3.0};
  EXPECT_EQ(message_of([&] { v.positive_each("kp", k); }),
            "controller parameter kp[3] = -3: must be a finite number > 0");
  EXPECT_EQ(message_of([&] { v.size("kp", k.size(), 7); }),
            "controller parameter kp: has 3 entries but the robot has 7 joints");
  EXPECT_NO_THROW(v.size("kp", k.size(), 3));
  EXPECT_NO_THROW(v.non_negative_each("kp", std::vector<double>{0.0, 1.0}));
  EXPECT_EQ(message_of([&] { v.in_range_each("kp", k, at_least(1.0), at_most(2.0)); }),
            "controller parameter kp[3] = -3: must be in [1, 2]");
  EXPECT_EQ(Validator::joint("c1", 0), "c1[1]");
}

TEST(Validator, FailForms) {
  const Validator v("tune option");
  EXPECT_EQ(message_of([&] { v.fail("method", "'x'", "must be one of a, b"); }),
            "tune option method = 'x': must be one of a, b");
  EXPECT_EQ(message_of([&] { v.fail("c1", "needs one entry per joint"); }),
            "tune option c1: needs one entry per joint");
  EXPECT_EQ(v.owner(), "tune option");
}

}  // namespace
}  // namespace dteach
