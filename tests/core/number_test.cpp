// Number text in and out. Expected values are the decimal literals themselves (the compiler's
// correctly rounded reading), independent of std::from_chars / std::to_chars.
#include "dteach/core/number.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace dteach {
namespace {

TEST(FormatShortest, ShortestTextThatReadsBack) {
  EXPECT_EQ(format_shortest(0.1), "0.1");
  EXPECT_EQ(format_shortest(-2.5), "-2.5");
  EXPECT_EQ(format_shortest(100.0), "100");
  EXPECT_EQ(format_shortest(1e-300), "1e-300");
  EXPECT_EQ(format_shortest(std::numeric_limits<double>::infinity()), "inf");
  // 0.1 + 0.2 is not 0.3: the text must keep every digit that tells them apart.
  EXPECT_EQ(format_shortest(0.1 + 0.2), "0.30000000000000004");
}

TEST(ParseNumber, WholeTextOnly) {
  EXPECT_EQ(parse_number("0.25"), 0.25);
  EXPECT_EQ(parse_number("-1e-3"), -0.001);
  EXPECT_EQ(parse_number("8"), 8.0);
  EXPECT_EQ(parse_number("0.30000000000000004"), 0.1 + 0.2);
  EXPECT_FALSE(parse_number(""));
  EXPECT_FALSE(parse_number(" 1"));
  EXPECT_FALSE(parse_number("1 "));
  EXPECT_FALSE(parse_number("+1"));
  EXPECT_FALSE(parse_number("1,5"));
  EXPECT_FALSE(parse_number("0.8x"));
  EXPECT_FALSE(parse_number("1e"));
  EXPECT_FALSE(parse_number("0x10"));
  EXPECT_FALSE(parse_number("zero"));
  EXPECT_FALSE(parse_number("1e999"));  // out of range, not silently infinity
  const std::optional<double> minus_zero = parse_number("-0");
  ASSERT_TRUE(minus_zero);
  EXPECT_TRUE(std::signbit(*minus_zero));
}

TEST(ParseNumber, NanAndInfAreNumbersButNotFinite) {
  const std::optional<double> nan = parse_number("nan");
  ASSERT_TRUE(nan);
  EXPECT_TRUE(std::isnan(*nan));
  EXPECT_EQ(parse_number("-inf"), -std::numeric_limits<double>::infinity());
  EXPECT_FALSE(parse_finite("nan"));
  EXPECT_FALSE(parse_finite("inf"));
  EXPECT_FALSE(parse_finite("-inf"));
  EXPECT_EQ(parse_finite("1e300"), 1e300);
  EXPECT_EQ(parse_finite("-0.5"), -0.5);
  EXPECT_FALSE(parse_finite("0.5 "));
}

}  // namespace
}  // namespace dteach
