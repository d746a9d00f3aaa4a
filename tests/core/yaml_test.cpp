// The YAML accessors' located messages; expected strings written out by hand (line and column
// are 1-based, as editors show them).
#include "dteach/core/yaml.hpp"

#include <gtest/gtest.h>

#include <array>
#include <string>
#include <string_view>

#include "dteach/core/error.hpp"

namespace dteach {
namespace {

std::string message_of(auto&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

const std::string kOrigin = "file 'c.yaml'";

TEST(Yaml, SizeIsBoundedAndManyKeysAreRead) {
  // A 40 MB list took 8 GB before any check could refuse it: past 16 MiB the text is refused
  // before yaml-cpp sees it.
  const std::string big = "c1: [" + std::string((std::size_t{16} << 20) + 1, ' ') + "1]\n";
  EXPECT_EQ(message_of([&] { (void)yaml::parse(big, kOrigin); }),
            "file 'c.yaml': " + std::to_string(big.size()) +
                " bytes of YAML; a configuration file is at most 16777216 bytes (16 MiB)");
  // 40 000 distinct keys: accepted (the duplicate scan, quadratic, took 40 s for 100 000; its
  // speed is not asserted here), and a repeated one still named.
  std::string many;
  for (int k = 0; k < 40000; ++k) many += "k" + std::to_string(k) + ": 1\n";
  const YAML::Node root = yaml::parse(many, kOrigin);
  EXPECT_EQ(yaml::entries(root, kOrigin, "").size(), 40000U);
  EXPECT_EQ(
      message_of([&] { (void)yaml::entries(yaml::parse(many + "k7: 2\n", kOrigin), kOrigin, ""); }),
      "file 'c.yaml', line 40001, column 1: k7: given twice");
}

TEST(Yaml, NumbersReadsAListAndNamesTheBadEntry) {
  const YAML::Node root = yaml::parse("c1: [1, 2.5, -3e-1]\n", kOrigin);
  const std::vector<double> v = yaml::numbers(root["c1"], kOrigin, "c1");
  ASSERT_EQ(v.size(), 3u);
  EXPECT_EQ(v[0], 1.0);
  EXPECT_EQ(v[1], 2.5);
  EXPECT_EQ(v[2], -0.3);
  const YAML::Node bad = yaml::parse("c1: [1, x]\n", kOrigin);
  EXPECT_EQ(message_of([&] { (void)yaml::numbers(bad["c1"], kOrigin, "c1"); }),
            "file 'c.yaml', line 1, column 9: c1[2]: 'x' is not a number");
  const YAML::Node empty = yaml::parse("c1: []\n", kOrigin);
  EXPECT_EQ(message_of([&] { (void)yaml::numbers(empty["c1"], kOrigin, "c1", "a list of thresholds"); }),
            "file 'c.yaml', line 1, column 5: c1: expected a list of thresholds, found an empty list");
}

TEST(Yaml, OnlyKeysNamesTheUnknownKeyAndTheKnownOnes) {
  const YAML::Node root = yaml::parse("rec:\n  a: 1\n  b: 2\n", kOrigin);
  constexpr std::array<std::string_view, 1> known{"a"};
  EXPECT_EQ(message_of([&] { yaml::only_keys(root["rec"], kOrigin, "rec", known); }),
            "file 'c.yaml', line 3, column 6: rec.b: unknown key (expected a)");
  constexpr std::array<std::string_view, 2> both{"a", "b"};
  EXPECT_NO_THROW(yaml::only_keys(root["rec"], kOrigin, "rec", both));
}

TEST(Yaml, QuotedEscapesAndReadsBack) {
  // Expected text written out by hand from YAML 1.2's double-quoted escapes.
  EXPECT_EQ(yaml::quoted("panda_joint1"), "\"panda_joint1\"");
  EXPECT_EQ(yaml::quoted("a\nb\t\"c\"\\\x01\x7f\r"), "\"a\\nb\\t\\\"c\\\"\\\\\\x01\\x7f\\r\"");
  constexpr char kNasty[] = "x: [1]\n# not a comment \x1b[31m\0end";
  const std::string nasty(kNasty, sizeof kNasty - 1);  // with its NUL byte
  const YAML::Node back = yaml::parse("k: " + yaml::quoted(nasty) + "\n", kOrigin);
  EXPECT_EQ(yaml::scalar(back["k"], kOrigin, "k"), nasty);
  EXPECT_EQ(yaml::quoted(nasty).find('\n'), std::string::npos);  // one line
}

}  // namespace
}  // namespace dteach
