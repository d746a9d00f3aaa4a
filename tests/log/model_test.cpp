#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "dteach/log/log.hpp"

namespace dteach::log {
namespace {

Layout layout7() {
  Layout l;
  l.dof = 7;
  l.set_channel(Channel::tau_ext, true);
  return l;
}

JointLog small_log(int n = 5) {
  JointLog log;
  log.layout = layout7();
  log.meta.dof = 7;
  log.samples.resize(log.layout, n);
  for (int i = 0; i < n; ++i) log.samples.t[i] = 0.01 * i;
  log.samples[Channel::q].setZero();
  log.samples[Channel::dq].setZero();
  log.samples[Channel::tau_ext].setZero();
  return log;
}

template <typename F>
std::string message_of(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "<no InputError>";
}

TEST(Codes, NamesAndCodesRoundTrip) {
  for (int i = 0; i < kBehaviorStateCount; ++i) {
    const auto s = static_cast<BehaviorState>(i);
    EXPECT_EQ(parse_behavior_state(to_string(s)), s);
    EXPECT_EQ(parse_behavior_state(std::to_string(i)), s);
  }
  for (int i = 0; i < kLabelKindCount; ++i) {
    const auto k = static_cast<LabelKind>(i);
    EXPECT_EQ(parse_label_kind(to_string(k)), k);
  }
  EXPECT_EQ(parse_behavior_state("force_free"), BehaviorState::force_free);
  EXPECT_EQ(static_cast<int>(BehaviorState::tracking), 4);  // fixed by docs/formats.md
  EXPECT_EQ(static_cast<int>(LabelKind::noise), 7);
  EXPECT_FALSE(parse_behavior_state("9").has_value());
  EXPECT_FALSE(parse_behavior_state("2x").has_value());
  EXPECT_FALSE(parse_behavior_state("").has_value());
  EXPECT_FALSE(parse_label_kind("tap").has_value());
  EXPECT_FALSE(parse_label_kind("0").has_value());  // label kinds by name only
}

TEST(Layout, RequiresQDqAndOneTorque) {
  Metadata m;
  Where w;
  w.file = "f.h5";
  Layout l = layout7();
  EXPECT_NO_THROW(validate_layout(l, m, w));
  l.set_channel(Channel::tau_ext, false);
  EXPECT_NE(message_of([&] { validate_layout(l, m, w); }).find("tau_J and tau_ext"),
            std::string::npos);
  l.set_channel(Channel::tau_J, true);
  EXPECT_NO_THROW(validate_layout(l, m, w));
  l.dof = 0;
  EXPECT_NE(message_of([&] { validate_layout(l, m, w); }).find("f.h5"), std::string::npos);
  l.dof = 7;
  m.dof = 6;
  EXPECT_NE(message_of([&] { validate_layout(l, m, w); }).find("dof 6"), std::string::npos);
}

TEST(Labels, RangeOrderKindAndJointChecked) {
  Where w;
  w.log = "run";
  std::vector<Label> ok = {{LabelKind::double_tap, 0.0, 1.0, 3}, {LabelKind::push, 0.5, 0.5, 0}};
  EXPECT_NO_THROW(validate_labels(ok, 0.0, 1.0, 7, w));
  std::vector<Label> reversed = {{LabelKind::push, 0.6, 0.5, 0}};
  EXPECT_NE(message_of([&] { validate_labels(reversed, 0, 1, 7, w); }).find("t_end < t_start"),
            std::string::npos);
  std::vector<Label> outside = {{LabelKind::push, 0.5, 1.5, 0}};
  EXPECT_NE(message_of([&] { validate_labels(outside, 0, 1, 7, w); }).find("outside"),
            std::string::npos);
  std::vector<Label> bad_joint = {{LabelKind::push, 0.1, 0.2, 8}};
  EXPECT_NE(message_of([&] { validate_labels(bad_joint, 0, 1, 7, w); }).find("joint 8"),
            std::string::npos);
  std::vector<Label> bad_kind = {{static_cast<LabelKind>(42), 0.1, 0.2, 0}};
  EXPECT_NE(message_of([&] { validate_labels(bad_kind, 0, 1, 7, w); }).find("42"),
            std::string::npos);
}

TEST(SampleValidator, StrictlyIncreasingAcrossBlocks) {
  Layout l = layout7();
  SampleValidator v(l, {});
  Where w;
  w.file = "x.csv";
  SampleBlock a;
  a.resize(l, 2);
  a.t << 0.0, 0.01;
  for (auto& m : a.channel) m.setZero();
  v.check(a, w, 1);
  SampleBlock b = a;
  b.t << 0.01, 0.02;  // first row repeats the last timestamp of the previous block
  const std::string msg = message_of([&] { v.check(b, w, 3); });
  EXPECT_NE(msg.find("row 3"), std::string::npos) << msg;
  EXPECT_NE(msg.find("strictly increasing"), std::string::npos) << msg;
}

TEST(SampleValidator, NanRefusedOrCounted) {
  Layout l = layout7();
  SampleBlock a;
  a.resize(l, 3);
  a.t << 0.0, 0.1, 0.2;
  for (auto& m : a.channel) m.setZero();
  a[Channel::tau_ext](2, 4) = std::numeric_limits<double>::quiet_NaN();
  a[Channel::dq](0, 0) = std::numeric_limits<double>::infinity();
  Where w;
  SampleValidator strict(l, {});
  const std::string msg = message_of([&] { strict.check(a, w, 0); });
  EXPECT_NE(msg.find("row 0"), std::string::npos) << msg;
  EXPECT_NE(msg.find("dq1"), std::string::npos) << msg;
  SampleValidator lenient(l, ReadOptions{.allow_nan = true});
  lenient.check(a, w, 0);
  EXPECT_EQ(lenient.non_finite_count(), 2);
}

TEST(Validate, WholeLogShapes) {
  JointLog log = small_log();
  EXPECT_NO_THROW(validate(log, {}, {}));
  log.samples[Channel::dq].resize(5, 6);
  EXPECT_NE(message_of([&] { validate(log, {}, {}); }).find("dq is 5x6"), std::string::npos);
  JointLog absent_with_data = small_log();
  absent_with_data.samples[Channel::tau_J].resize(5, 7);
  EXPECT_NE(message_of([&] { validate(absent_with_data, {}, {}); }).find("absent"),
            std::string::npos);
  JointLog empty = small_log(0);
  EXPECT_NE(message_of([&] { validate(empty, {}, {}); }).find("no samples"), std::string::npos);
  JointLog bad_state = small_log();
  bad_state.layout.has_state = true;
  bad_state.samples.state = Eigen::VectorXi::Constant(5, 1);
  EXPECT_NO_THROW(validate(bad_state, {}, {}));
  bad_state.samples.state[3] = 99;
  EXPECT_NE(message_of([&] { validate(bad_state, {}, {}); }).find("state code 99"),
            std::string::npos);
}

}  // namespace
}  // namespace dteach::log
