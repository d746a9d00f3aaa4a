// Column maps against headers in the layouts the presets document. Expected roles, scales and
// messages are written out by hand from those layouts (libfranka's logToCSV header is rebuilt
// here from its documented field order, not taken from dteach).
#include "dteach/log/columns.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "dteach/core/yaml.hpp"

namespace dteach::log {
namespace {

std::vector<std::string> indexed(const std::string& prefix, int n, const std::string& open = "[",
                                 const std::string& close = "]") {
  std::vector<std::string> v;
  for (int i = 0; i < n; ++i) v.push_back(prefix + open + std::to_string(i) + close);
  return v;
}

void append(std::vector<std::string>& a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
}

/// libfranka logToCSV: time, success_rate, 6 state arrays of 7, cmd q_d, dq_d (7), O_T_EE_d (16),
/// O_dP_EE_d (6), tau_J_d (7): 87 columns.
std::vector<std::string> libfranka_header() {
  std::vector<std::string> h{"time", "success_rate"};
  for (const char* f : {"state.q", "state.q_d", "state.dq", "state.dq_d", "state.tau_J",
                        "state.tau_ext_hat_filtered", "cmd.q_d", "cmd.dq_d"}) {
    append(h, indexed(f, 7));
  }
  append(h, indexed("cmd.O_T_EE_d", 16));
  append(h, indexed("cmd.O_dP_EE_d", 6));
  append(h, indexed("cmd.tau_J_d", 7));
  return h;
}

std::vector<std::string> joint_states_header(int joints) {
  std::vector<std::string> h{"%time", "field.header.seq", "field.header.stamp",
                             "field.header.frame_id"};
  for (const char* f : {"field.name", "field.position", "field.velocity", "field.effort"}) {
    append(h, indexed(f, joints, "", ""));
  }
  return h;
}

std::string message_of(auto&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

ColumnMap map_of(const std::string& yaml_text) {
  const YAML::Node root = yaml::parse(yaml_text, "test map");
  ColumnMap m = parse_column_map(root["columns"], "test map", "columns");
  m.name = "test";
  return m;
}

TEST(ColumnMap, PresetsShipAndAreValid) {
  ASSERT_EQ(column_presets().size(), 3u);
  for (std::string_view p : column_presets()) {
    const auto m = column_preset(p);
    ASSERT_TRUE(m) << p;
    EXPECT_NO_THROW(m->validate()) << p;
    EXPECT_EQ(m->name, p);
  }
  EXPECT_FALSE(column_preset("nope"));
  EXPECT_EQ(message_of([] { (void)load_column_map("nope"); }),
            "column map 'nope': neither a preset (franka_ros, joint_states, libfranka) nor an "
            "existing file");
}

TEST(ColumnMap, LibfrankaHeaderMapsEveryColumn) {
  const auto h = libfranka_header();
  ASSERT_EQ(h.size(), 87u);
  const MappedHeader m = match_header(*column_preset("libfranka"), h, Where{"f.csv", "", 1, ""});
  EXPECT_EQ(m.layout.dof, 7);
  EXPECT_TRUE(m.layout.has_channel(Channel::q));
  EXPECT_TRUE(m.layout.has_channel(Channel::dq));
  EXPECT_TRUE(m.layout.has_channel(Channel::tau_J));
  EXPECT_TRUE(m.layout.has_channel(Channel::tau_ext));
  EXPECT_FALSE(m.layout.has_channel(Channel::tau_ext_true));
  EXPECT_FALSE(m.layout.has_state);
  EXPECT_DOUBLE_EQ(m.time_scale, 1e-3);  // ms
  EXPECT_EQ(m.roles[0].kind, ColumnRole::Kind::time);
  EXPECT_EQ(m.roles[1].kind, ColumnRole::Kind::ignored);  // success_rate
  // state.q[0] is cell 2, state.q[6] cell 8, state.q_d[*] 9..15, state.dq[0] cell 16.
  EXPECT_EQ(m.roles[2].kind, ColumnRole::Kind::channel);
  EXPECT_EQ(m.roles[2].channel, Channel::q);
  EXPECT_EQ(m.roles[2].joint, 0);
  EXPECT_EQ(m.roles[8].joint, 6);
  EXPECT_EQ(m.roles[9].kind, ColumnRole::Kind::ignored);
  EXPECT_EQ(m.roles[16].channel, Channel::dq);
  EXPECT_EQ(m.roles[16].joint, 0);
  // tau_ext_hat_filtered[3] = 2 + 5 * 7 + 3
  EXPECT_EQ(m.roles[40].channel, Channel::tau_ext);
  EXPECT_EQ(m.roles[40].joint, 3);
  EXPECT_EQ(m.roles[40].scale, -1.0);  // libfranka's sign is the opposite of dteach's
  for (std::size_t k = 44; k < h.size(); ++k) EXPECT_EQ(m.roles[k].kind, ColumnRole::Kind::ignored);
  EXPECT_EQ(suggest_preset(h), "libfranka");
  EXPECT_EQ(column_preset("libfranka")->robot, "panda");
}

TEST(ColumnMap, UnknownColumnsAreListedInOneMessageWithAPresetHint) {
  auto h = libfranka_header();
  h.push_back("my_extra");
  h.push_back("other");
  const ColumnMap strict = map_of(
      "columns: {time: {column: time, unit: ms}, first_index: 0, q: 'state.q[{j}]', "
      "dq: 'state.dq[{j}]', tau_J: 'state.tau_J[{j}]'}");
  const std::string msg = message_of([&] { (void)match_header(strict, h, Where{"f.csv", "", 1, ""}); });
  // success_rate 1, q_d 7, dq_d 7, tau_ext_hat_filtered 7, cmd.* 7+7+16+6+7 = 43, extra 2: 67
  EXPECT_NE(msg.find("file 'f.csv', row 1: 67 columns the column map 'test' neither maps nor "
                     "ignores: 'success_rate', 'state.q_d[0]'"),
            std::string::npos)
      << msg;
  EXPECT_NE(msg.find(", ... (add them to its 'ignore:' list or map them)"), std::string::npos) << msg;
  EXPECT_NE(msg.find("; the file looks like the layout of the preset 'libfranka'"), std::string::npos) << msg;
}

TEST(ColumnMap, DegreesSignsAndMixedJointBases) {
  // The hand-written logger of the issue: time_ns, degrees, panda_joint1_position (1-based),
  // tau_ext_hat_filtered_0 (0-based), sign flipped.
  const ColumnMap m = map_of(
      "columns:\n  time: {column: time_ns, unit: ns}\n  angles: deg\n"
      "  q: panda_joint{j}_position\n  dq: panda_joint{j}_velocity\n"
      "  tau_ext: {pattern: 'tau_ext_hat_filtered_{j}', first_index: 0, sign: -1}\n");
  const std::vector<std::string> h{"time_ns", "panda_joint1_position", "panda_joint2_position",
                                   "panda_joint1_velocity", "panda_joint2_velocity",
                                   "tau_ext_hat_filtered_0", "tau_ext_hat_filtered_1"};
  const MappedHeader r = match_header(m, h, Where{});
  EXPECT_EQ(r.layout.dof, 2);
  EXPECT_DOUBLE_EQ(r.time_scale, 1e-9);
  EXPECT_DOUBLE_EQ(r.roles[1].scale, std::numbers::pi / 180.0);  // deg -> rad
  EXPECT_DOUBLE_EQ(r.roles[3].scale, std::numbers::pi / 180.0);  // deg/s -> rad/s
  EXPECT_EQ(r.roles[5].scale, -1.0);
  EXPECT_EQ(r.roles[5].joint, 0);
  EXPECT_EQ(r.roles[6].joint, 1);
  EXPECT_EQ(r.roles[2].joint, 1);
}

TEST(ColumnMap, GapsCountsAndDuplicatesAreRefused) {
  const ColumnMap m = map_of("columns: {q: 'q{j}', dq: 'dq{j}', tau_J: 'tau{j}'}");
  EXPECT_EQ(message_of([&] {
              (void)match_header(m, std::vector<std::string>{"t", "q1", "q3", "dq1", "dq2", "dq3", "tau1", "tau2", "tau3"}, Where{});
            }),
            "missing column 'q2' (q of joint 2; the file has q up to joint 3)");
  EXPECT_EQ(message_of([&] {
              (void)match_header(m, std::vector<std::string>{"t", "q1", "dq1", "dq2", "tau1"}, Where{});
            }),
            "q has 1 joints but dq has 2; every channel needs the same joint count");
  EXPECT_EQ(message_of([&] {
              (void)match_header(m, std::vector<std::string>{"t", "q1", "dq1", "tau1", "q1"}, Where{"f.csv", "", 1, ""});
            }),
            "file 'f.csv', row 1, column 'q1': duplicate column (header cells 2 and 5)");
  EXPECT_EQ(message_of([&] {
              (void)match_header(m, std::vector<std::string>{"time", "q1", "dq1", "tau1"}, Where{});
            }),
            "1 column the column map 'test' neither maps nor ignores: 'time' (add them to its "
            "'ignore:' list or map them)");
}

TEST(ColumnMap, JointStatesWithFingersTakeTheArmJoints) {
  const auto h = joint_states_header(9);
  EXPECT_EQ(match_header(*column_preset("joint_states"), h, Where{}).layout.dof, 9);
  ColumnMap arm = *column_preset("joint_states");
  arm.dof = 7;
  const MappedHeader r = match_header(arm, h, Where{});
  EXPECT_EQ(r.layout.dof, 7);
  // field.position7 (cell 4 + 9 + 7) is a finger joint: ignored
  EXPECT_EQ(r.roles[4 + 9 + 7].kind, ColumnRole::Kind::ignored);
  EXPECT_EQ(r.roles[4 + 9 + 6].kind, ColumnRole::Kind::channel);
  EXPECT_EQ(r.roles[4 + 9 + 6].joint, 6);
  EXPECT_EQ(suggest_preset(h), "joint_states");
  EXPECT_FALSE(suggest_preset(std::vector<std::string>{"t", "q1", "dq1", "tau_J1"}));
}

TEST(ColumnMap, InvalidMapsNameTheField) {
  EXPECT_EQ(message_of([] { (void)map_of("columns: {q: 'q', dq: 'dq{j}', tau_J: 't{j}'}"); }),
            "test map, line 1, column 10: column map q = 'q': must contain {j} exactly once "
            "(where the joint index is)");
  EXPECT_EQ(message_of([] { (void)map_of("columns: {dq: 'dq{j}', tau_J: 't{j}'}"); }),
            "test map, line 1, column 10: column map q, dq: both must be mapped (they are "
            "required in every log)");
  EXPECT_EQ(message_of([] { (void)map_of("columns: {q: 'q{j}', dq: 'dq{j}', tau_J: 't{j}', angles: grad}"); }),
            "test map, line 1, column 58: columns.angles: expected rad or deg (the unit of q and dq)");
  EXPECT_EQ(message_of([] { (void)map_of("columns: {q: 'q{j}', dq: 'dq{j}', tau_J: 't{j}', speed: 1}"); }),
            "test map, line 1, column 57: columns.speed: unknown key (expected time, angles, "
            "first_index, q, dq, tau_J, tau_ext, tau_ext_true, state, ignore, description, dof, "
            "robot)");
}

TEST(ColumnMap, ToYamlReadsBackToTheSameMap) {
  for (std::string_view p : column_presets()) {
    const ColumnMap m = *column_preset(p);
    const YAML::Node node = yaml::parse(m.to_yaml(), "round trip");
    ColumnMap back = parse_column_map(node, "round trip", "columns");
    back.name = m.name;
    EXPECT_EQ(back.to_yaml(), m.to_yaml()) << p;
    EXPECT_EQ(back.time_column, m.time_column);
    EXPECT_EQ(back.state_values, m.state_values);
    EXPECT_EQ(back.ignore, m.ignore);
    EXPECT_EQ(back.robot, m.robot);
    EXPECT_EQ(m.to_yaml().find('\n'), std::string::npos);  // one metadata line
  }
}

TEST(TimeConverter, NanosecondEpochStampsStayExact) {
  // 1702800000.123456789 s: beyond 2^53 ns, so as a double it would be off by up to 128 ns.
  TimeConverter c(TimeUnit::ns, TimeOrigin::automatic);
  ASSERT_TRUE(c.start("1702800000123456789"));
  double t = -1.0;
  ASSERT_TRUE(c.convert("1702800000123456789", t));
  EXPECT_EQ(t, 0.0);
  ASSERT_TRUE(c.convert("1702800000124456790", t));
  EXPECT_EQ(t, 1000001.0 * 1e-9);  // the exact difference, 1000001 ns, then scaled once
  EXPECT_EQ(c.origin_text(), "1702800000123456789 ns");
  EXPECT_FALSE(c.convert("x", t));
}

TEST(TimeConverter, OriginsAndUnits) {
  TimeConverter keep(TimeUnit::ms, TimeOrigin::keep);
  ASSERT_TRUE(keep.start("5000"));
  double t = 0.0;
  ASSERT_TRUE(keep.convert("5001", t));
  EXPECT_DOUBLE_EQ(t, 5.001);
  EXPECT_EQ(keep.origin_text(), "");
  // automatic: 5 s is not an epoch time, kept; 1.7e9 s is, subtracted.
  TimeConverter small(TimeUnit::s, TimeOrigin::automatic);
  ASSERT_TRUE(small.start("5.0"));
  ASSERT_TRUE(small.convert("5.5", t));
  EXPECT_EQ(t, 5.5);
  TimeConverter epoch(TimeUnit::s, TimeOrigin::automatic);
  ASSERT_TRUE(epoch.start("1702800000.25"));
  ASSERT_TRUE(epoch.convert("1702800000.5", t));
  EXPECT_EQ(t, 0.25);
  TimeConverter first(TimeUnit::us, TimeOrigin::first);
  ASSERT_TRUE(first.start("100"));
  ASSERT_TRUE(first.convert("350", t));
  EXPECT_DOUBLE_EQ(t, 250e-6);
}

}  // namespace
}  // namespace dteach::log
