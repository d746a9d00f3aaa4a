// The ROS 2 bag log source (libs/log/src/bag_reader and its storages): the session that
// tests/log/rosbag/make_bags.mjs wrote with @mcap/core / @foxglove/cdr (and make_db3.py with
// Python's sqlite3) reads back sample for sample as the reference CSV it wrote beside it, from
// every storage and compression, indexed or streamed; topic choice, clocks, joint names and the
// malformed bags' one-line errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "dteach/log/io.hpp"

namespace {

namespace fs = std::filesystem;
using namespace dteach::log;

fs::path fixtures() {
  const char* dir = std::getenv("DTEACH_ROSBAG_FIXTURES");
  return dir ? fs::path(dir) : fs::path();
}
fs::path session(const std::string& name) { return fixtures() / "session" / name; }
fs::path bad(const std::string& name) { return fixtures() / "bad" / name; }

JointLog read_bag(const fs::path& p, const ReadOptions& o = {}) {
  const fs::path paths[] = {p};
  const auto refs = list_logs(paths);
  EXPECT_EQ(refs.size(), 1u);
  EXPECT_EQ(refs.front().format, Format::rosbag);
  return read_log(refs.front(), o);
}

std::string error_of(const fs::path& p, const ReadOptions& o = {}) {
  try {
    (void)read_bag(p, o);
  } catch (const dteach::InputError& e) {
    return e.what();
  }
  return "(no error)";
}

class BagTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // The fixtures are a FIXTURES_REQUIRED dependency: without them the run is broken.
    if (fixtures().empty()) GTEST_FAIL() << "DTEACH_ROSBAG_FIXTURES not set: run through ctest";
  }
};

class BagStorages : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    // The fixtures are a FIXTURES_REQUIRED dependency: without them the run is broken.
    if (fixtures().empty()) GTEST_FAIL() << "DTEACH_ROSBAG_FIXTURES not set: run through ctest";
  }
};

TEST_P(BagStorages, SameSamplesAndLabelsAsTheReferenceCsv) {
  const JointLog ref = read_log({session("session.csv"), "session", Format::csv});
  const JointLog bag = read_bag(session(GetParam()));
  ASSERT_EQ(bag.size(), 4001);
  ASSERT_EQ(bag.size(), ref.size());
  EXPECT_EQ(bag.layout, ref.layout);
  EXPECT_EQ(bag.t(), ref.t());
  for (Channel c : {Channel::q, Channel::dq, Channel::tau_J, Channel::tau_ext}) {
    EXPECT_EQ(bag.samples[c], ref.samples[c]) << channel_name(c);
  }
  // The sidecar lies beside the bag (directory or bare file), not beside a storage file in it.
  const bool storage_file_in_bag =
      GetParam().find('/') != std::string::npos && GetParam().back() != '/';
  if (!storage_file_in_bag) {
    EXPECT_EQ(bag.labels, ref.labels);
    EXPECT_FALSE(bag.labels.empty());
  }
  EXPECT_EQ(bag.meta.robot, "panda");
  EXPECT_EQ(bag.meta.extra.at("ros_topic"), "/franka_robot_state_broadcaster/robot_state");
  EXPECT_EQ(bag.meta.extra.at("ros_type"), "franka_msgs/msg/FrankaState");
  EXPECT_EQ(bag.meta.extra.at("dteach_time_origin"), "1702800000123456789 ns");
}

INSTANTIATE_TEST_SUITE_P(Session, BagStorages,
                         ::testing::Values("bag_none", "bag_lz4", "bag_zstd", "bag_zstd/",
                                           "bag_zstd/bag_zstd_0.mcap", "nosummary.mcap",
                                           "bigendian.mcap", "bag_db3", "bag_db3/bag_db3_0.db3"));

TEST_F(BagTest, JointStatesByNameFromEveryStorage) {
  const JointLog ref = read_log({session("session.csv"), "session", Format::csv});
  for (const char* name : {"bag_zstd", "nosummary.mcap", "bag_db3", "bigendian.mcap"}) {
    ReadOptions o;
    o.bag.topic = "/joint_states";
    const JointLog js = read_bag(session(name), o);
    EXPECT_EQ(js.size(), ref.size()) << name;
    EXPECT_FALSE(js.layout.has_channel(Channel::tau_ext)) << name;
    EXPECT_EQ(js.t(), ref.t()) << name;
    EXPECT_EQ(js.q(), ref.q()) << name;
    EXPECT_EQ(js.dq(), ref.dq()) << name;
    EXPECT_EQ(js.tau_J(), ref.tau_J()) << name;
    EXPECT_EQ(js.meta.extra.at("ros_type"), "sensor_msgs/msg/JointState");
  }
  // A bag with only JointState: the default choice falls to it.
  EXPECT_EQ(read_bag(session("jointstates.mcap")).meta.extra.at("ros_topic"), "/joint_states");
}

TEST_F(BagTest, ReceiveTime) {
  // make_bags.mjs: a FrankaState is received 150 us + (k * 7919 mod 100000) ns + 1 us after its
  // stamp; relative to the first message (k = 0) the offset is (k * 7919 mod 100000) ns.
  const JointLog ref = read_log({session("session.csv"), "session", Format::csv});
  ReadOptions o;
  o.bag.time = BagTime::receive;
  for (const char* name : {"bag_zstd", "bag_db3"}) {
    const JointLog r = read_bag(session(name), o);
    ASSERT_EQ(r.size(), ref.size());
    for (Index k : {Index{0}, Index{1}, Index{17}, Index{4000}}) {
      const auto stamp = static_cast<long long>(std::llround(ref.t()[k] * 1e9));
      const double want = static_cast<double>(stamp + (k * 7919) % 100000) / 1e9;
      EXPECT_EQ(r.t()[k], want) << name << " k " << k;
    }
    EXPECT_EQ(r.meta.extra.at("ros_time"), "receive time");
  }
}

TEST_F(BagTest, JointNamesFromTheRobot) {
  ReadOptions o;
  o.bag.topic = "/joint_states";
  o.bag.joint_names = {"panda_joint7", "panda_joint6", "panda_joint5", "panda_joint4",
                       "panda_joint3", "panda_joint2", "panda_joint1"};
  const JointLog rev = read_bag(session("bag_zstd"), o);
  const JointLog ref = read_log({session("session.csv"), "session", Format::csv});
  for (int j = 0; j < 7; ++j) EXPECT_EQ(rev.q().col(j), ref.q().col(6 - j)) << j;
  EXPECT_EQ(rev.meta.robot, "");
  o.bag.joint_names = {"fr3_joint1", "panda_joint2"};
  EXPECT_NE(error_of(session("bag_zstd"), o).find("JointState names lack the robot's joint fr3_joint1"),
            std::string::npos);
}

TEST_F(BagTest, TopicChoice) {
  ReadOptions o;
  o.bag.topic = "/nope";
  const std::string e = error_of(session("bag_zstd"), o);
  EXPECT_NE(e.find("no topic '/nope' in the bag (topics: '/franka_robot_state_broadcaster/robot_state' "
                   "(franka_msgs/msg/FrankaState, 4001 messages), '/joint_states' "
                   "(sensor_msgs/msg/JointState, 4001 messages), '/rosout' (rcl_interfaces/msg/Log, 9 "
                   "messages))"),
            std::string::npos)
      << e;
  o.bag.topic = "/rosout";
  EXPECT_NE(error_of(session("bag_zstd"), o).find("type 'rcl_interfaces/msg/Log' is not one dteach decodes"),
            std::string::npos);
  const std::string two = error_of(bad("twotopics.mcap"));
  EXPECT_NE(two.find("2 sensor_msgs/msg/JointState topics; choose one with --topic (candidates: "
                     "'/joint_states' (sensor_msgs/msg/JointState, 120 messages), '/franka/joint_states' "
                     "(sensor_msgs/msg/JointState, 120 messages))"),
            std::string::npos)
      << two;
}

TEST_F(BagTest, TruncatedBagReadsToItsCutWithAWarning) {
  const fs::path p = bad("truncated.mcap");
  const fs::path paths[] = {p};
  const auto reader = open_log(list_logs(paths).front());
  const LogHeader& h = reader->header();
  ASSERT_EQ(h.warnings.size(), 1u);
  EXPECT_NE(h.warnings[0].find("truncated at byte " + std::to_string(fs::file_size(p))),
            std::string::npos)
      << h.warnings[0];
  EXPECT_NE(h.warnings[0].find("inside a chunk record"), std::string::npos) << h.warnings[0];
  // 120 FrankaStates were written; the cut is half-way through the last of several chunks,
  // so some but not all are there, the complete ones of the cut chunk included.
  EXPECT_LT(h.samples, 120);
  EXPECT_GT(h.samples, 60);
  JointLog log = read_log(list_logs(paths).front());
  ASSERT_EQ(log.size(), h.samples);
  // make_bags.mjs "bad": sample k at t = k / 100 s, q_j = 0.1 + 0.001 k + 0.01 j.
  for (Index k = 0; k < log.size(); ++k) {
    EXPECT_NEAR(log.t()[k], static_cast<double>(k) / 100, 1e-12);
    EXPECT_DOUBLE_EQ(log.q()(k, 2), 0.1 + 0.001 * static_cast<double>(k) + 0.02);
  }
}

TEST_F(BagTest, MalformedBagsOneLocatedLine) {
  const std::string crc = error_of(bad("crc.mcap"));
  EXPECT_NE(crc.find("file '" + bad("crc.mcap").string() + "', offset "), std::string::npos) << crc;
  EXPECT_NE(crc.find(": chunk: chunk CRC mismatch: the records' CRC-32 is 0x"), std::string::npos) << crc;
  const std::string comp = error_of(bad("compression.mcap"));
  EXPECT_NE(comp.find("chunk: unknown chunk compression 'brotli' (expected none, lz4 or zstd)"),
            std::string::npos)
      << comp;
  const std::string schema = error_of(bad("schema.mcap"));
  EXPECT_NE(schema.find("topic '/joint_states': the schema (schema record id 1 in"), std::string::npos)
      << schema;
  EXPECT_NE(schema.find("does not match the declared type sensor_msgs/msg/JointState: field 3 is "
                        "'float32[] position', expected 'float64[] position'"),
            std::string::npos)
      << schema;
  const std::string storage = error_of(bad("nostorage"));
  EXPECT_EQ(storage, "bag '" + bad("nostorage").string() + "': storage file '" +
                         (bad("nostorage") / "nostorage_0.mcap").string() +
                         "' named by metadata.yaml (relative_file_paths) does not exist");
  const std::string joint = error_of(bad("missingjoint.mcap"));
  EXPECT_NE(joint.find("message 1: JointState names lack the robot's joint panda_joint4"),
            std::string::npos)
      << joint;
  for (const std::string* m : {&crc, &comp, &schema, &storage, &joint}) {
    EXPECT_EQ(m->find('\n'), std::string::npos) << *m;
  }
}

TEST_F(BagTest, ListingAndFilesRead) {
  const fs::path paths[] = {session("bag_zstd/")};
  const auto refs = list_logs(paths);
  ASSERT_EQ(refs.size(), 1u);
  EXPECT_EQ(refs[0].log, "bag_zstd");
  EXPECT_EQ(refs[0].file, session("bag_zstd"));
  const auto files = files_read(refs);
  EXPECT_NE(std::find(files.begin(), files.end(), session("bag_zstd") / "metadata.yaml"), files.end());
  EXPECT_NE(std::find(files.begin(), files.end(), session("bag_zstd") / "bag_zstd_0.mcap"), files.end());
  EXPECT_NE(std::find(files.begin(), files.end(), session("bag_zstd.labels.csv")), files.end());
  // A directory of logs takes the bag directories and .mcap files in it, in name order.
  const fs::path dir[] = {fixtures() / "session"};
  std::vector<std::string> names;
  for (const auto& r : list_logs(dir)) names.push_back(r.log + (r.format == Format::rosbag ? ":bag" : ""));
  EXPECT_EQ(names, (std::vector<std::string>{"bag_db3:bag", "bag_lz4:bag", "bag_none:bag", "bag_zstd:bag",
                                             "bigendian:bag", "jointstates:bag", "nosummary:bag",
                                             "session"}));
}

}  // namespace
