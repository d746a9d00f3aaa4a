// CDR decoding of JointState and FrankaState against payloads written by @foxglove/cdr's
// CdrWriter (tests/log/rosbag/make_bags.mjs cdr), little and big endian. The expected values are
// the ones make_bags.mjs writes (stated again here), never decoded by dteach first.
#include <gtest/gtest.h>

#include <array>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "cdr.hpp"
#include "ros_messages.hpp"

namespace {

namespace fs = std::filesystem;
using namespace dteach::log::detail;

fs::path fixtures() {
  const char* dir = std::getenv("DTEACH_ROSBAG_FIXTURES");
  return dir ? fs::path(dir) / "cdr" : fs::path();
}

std::vector<std::uint8_t> bytes(const std::string& name) {
  std::ifstream f(fixtures() / name, std::ios::binary);
  EXPECT_TRUE(f.good()) << "missing fixture " << (fixtures() / name);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

std::string text(const std::string& name) {
  const auto b = bytes(name);
  return {b.begin(), b.end()};
}

constexpr std::array<double, 7> kQ = {0.1, -0.2, 0.3, -1.5, 0.05, 1.6, 0.7};
constexpr std::array<double, 7> kDq = {0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07};
constexpr std::array<double, 7> kTauJ = {1.5, -2.5, 3.5, -4.5, 5.5, -6.5, 7.5};
constexpr std::array<double, 7> kTauExt = {0.25, 0.5, 0.75, 1, 1.25, 1.5, 1.75};
constexpr std::int64_t kStamp = 1702800000LL * 1000000000LL + 123456789LL;

std::vector<std::string> panda() {
  std::vector<std::string> j;
  for (int i = 1; i <= 7; ++i) j.push_back("panda_joint" + std::to_string(i));
  return j;
}

struct Out {
  std::array<double, 7> q{}, dq{}, tau_J{}, tau_ext{};
  ros::Row row() {
    ros::Row r;
    r.q = q.data();
    r.dq = dq.data();
    r.tau_J = tau_J.data();
    r.tau_ext = tau_ext.data();
    return r;
  }
};

class CdrTest : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    // The fixtures are a FIXTURES_REQUIRED dependency: without them the run is broken.
    if (fixtures().empty()) GTEST_FAIL() << "DTEACH_ROSBAG_FIXTURES not set: run through ctest";
  }
};

TEST_P(CdrTest, JointStateMatchedByNameNotPosition) {
  const auto msg = bytes("jointstate_" + GetParam() + ".bin");
  cdr::Reader r(msg);
  EXPECT_EQ(r.little_endian(), GetParam() == "le");
  ros::Decoder d(ros::MessageType::joint_state, panda());
  const dteach::log::Layout layout = d.layout_of(msg);
  EXPECT_EQ(layout.dof, 7);
  EXPECT_TRUE(layout.has_channel(dteach::log::Channel::tau_J));
  EXPECT_FALSE(layout.has_channel(dteach::log::Channel::tau_ext));
  Out o;
  ros::Row row = o.row();
  row.tau_ext = nullptr;
  d.decode(msg, row);
  EXPECT_EQ(row.stamp_ns, kStamp);
  // The message lists the joints as finger1, 4, 1, 7, 2, 6, 3, 5, finger2 (make_bags.mjs).
  for (int j = 0; j < 7; ++j) {
    EXPECT_EQ(o.q[j], kQ[j]) << j;
    EXPECT_EQ(o.dq[j], kDq[j]) << j;
    EXPECT_EQ(o.tau_J[j], kTauJ[j]) << j;
  }
}

TEST_P(CdrTest, FrankaStateFields) {
  const auto msg = bytes("frankastate_" + GetParam() + ".bin");
  ros::Decoder d(ros::MessageType::franka_state, panda());
  const dteach::log::Layout layout = d.layout_of(msg);
  EXPECT_TRUE(layout.has_channel(dteach::log::Channel::tau_ext));
  Out o;
  ros::Row row = o.row();
  d.decode(msg, row);
  EXPECT_EQ(row.stamp_ns, kStamp);
  EXPECT_EQ(o.q, kQ);
  EXPECT_EQ(o.dq, kDq);
  EXPECT_EQ(o.tau_J, kTauJ);
  EXPECT_EQ(o.tau_ext, kTauExt);
}

TEST_P(CdrTest, CutPayloadIsLocated) {
  auto msg = bytes("frankastate_" + GetParam() + ".bin");
  // 100 bytes off the end: robot_mode and the last float64 fields are gone (the error flags after
  // them are 72 bytes).
  msg.resize(msg.size() - 100);
  ros::Decoder d(ros::MessageType::franka_state, panda());
  Out o;
  ros::Row row = o.row();
  try {
    d.decode(msg, row);
    FAIL() << "a cut message decoded";
  } catch (const cdr::CdrError& e) {
    EXPECT_LT(e.offset(), msg.size() - 8);
    EXPECT_NE(std::string(e.what()).find("message ends inside a float64 array"), std::string::npos)
        << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(Endian, CdrTest, ::testing::Values("le", "be"));

TEST(Cdr, EncapsulationKindRefused) {
  const std::vector<std::uint8_t> pl = {0x00, 0x03, 0, 0, 1, 0, 0, 0};
  try {
    cdr::Reader r(pl);
    FAIL();
  } catch (const cdr::CdrError& e) {
    EXPECT_NE(std::string(e.what()).find("0x0003 is not plain CDR"), std::string::npos) << e.what();
  }
}

TEST(Cdr, HostileSequenceLengthRefusedBeforeAllocating) {
  // header stamp 0/0, frame_id "", then a name count of 2^31.
  const std::vector<std::uint8_t> m = {0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0,
                                       0, 0, 0, 0x80};
  ros::Decoder d(ros::MessageType::joint_state, panda());
  Out o;
  ros::Row row = o.row();
  try {
    d.decode(m, row);
    FAIL();
  } catch (const cdr::CdrError& e) {
    EXPECT_NE(std::string(e.what()).find("sequence length 2147483648 exceeds"), std::string::npos)
        << e.what();
    EXPECT_EQ(e.offset(), 20u);
  }
}

TEST(RosSchema, WriterSchemasMatchAndAChangedFieldDoesNot) {
  if (fixtures().empty()) GTEST_FAIL() << "DTEACH_ROSBAG_FIXTURES not set: run through ctest";
  EXPECT_EQ(ros::schema_mismatch(ros::MessageType::joint_state, text("jointstate.msg")), "");
  EXPECT_EQ(ros::schema_mismatch(ros::MessageType::franka_state, text("frankastate.msg")), "");
  std::string js = text("jointstate.msg");
  js.replace(js.find("float64[] velocity"), 18, "float32[] velocity");
  EXPECT_EQ(ros::schema_mismatch(ros::MessageType::joint_state, js),
            "field 4 is 'float32[] velocity', expected 'float64[] velocity'");
  EXPECT_NE(ros::schema_mismatch(ros::MessageType::franka_state, text("jointstate.msg")), "");
}

TEST(RosDecoder, MissingJointNamed) {
  if (fixtures().empty()) GTEST_FAIL() << "DTEACH_ROSBAG_FIXTURES not set: run through ctest";
  const auto msg = bytes("jointstate_le.bin");
  auto joints = panda();
  joints[2] = "fr3_joint3";
  ros::Decoder d(ros::MessageType::joint_state, joints);
  try {
    (void)d.layout_of(msg);
    FAIL();
  } catch (const ros::Mismatch& e) {
    EXPECT_NE(std::string(e.what()).find("lack the robot's joint fr3_joint3 (the message names: "
                                         "panda_finger_joint1, panda_joint4"),
              std::string::npos)
        << e.what();
  }
}

TEST(RosDecoder, FrankaStateNeedsSevenJoints) {
  EXPECT_THROW(ros::Decoder(ros::MessageType::franka_state, {"a", "b"}), ros::Mismatch);
}

}  // namespace
