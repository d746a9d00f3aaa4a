// Reading CSV logs in other layouts through column maps: values, units, signs, time origins,
// state value maps and the metadata that records the mapping. Files are written out by hand in
// the layouts of libfranka's logToCSV, a hand-written logger and franka_ros's FrankaState
// export; the expected numbers follow from them by hand (ms -> s, deg -> rad, sign flips).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <memory>
#include <numbers>
#include <string>

#include "dteach/core/error.hpp"
#include "dteach/log/columns.hpp"
#include "dteach/log/io.hpp"

namespace dteach::log {
namespace {

namespace fs = std::filesystem;

class MappedCsv : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("dteach_mapped_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path write(const std::string& name, const std::string& text) const {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
  static JointLog read(const fs::path& p, std::shared_ptr<const ColumnMap> map) {
    ReadOptions o;
    o.columns = std::move(map);
    return read_log({p, p.stem().string(), Format::csv}, o);
  }
  static std::string error_of(const fs::path& p, std::shared_ptr<const ColumnMap> map) {
    try {
      (void)read(p, std::move(map));
    } catch (const InputError& e) {
      return e.what();
    }
    return "(no error)";
  }
  static std::shared_ptr<const ColumnMap> preset(std::string_view name) {
    return std::make_shared<const ColumnMap>(*column_preset(name));
  }
  fs::path dir_;
};

/// A libfranka logToCSV file (always 7 joints); all 87 columns, none of them dteach names, so
/// the rows below carry 7 per array; joint j's q is 0.1 j, dq 0.01 j, tau_J j, tau_ext -j / 10.
std::string libfranka_csv(bool old_spelling) {
  const auto arr = [&](const std::string& f, int n) {
    std::string s;
    for (int i = 0; i < n; ++i) s += (i ? (old_spelling ? ", " : ",") : "") + f + "[" + std::to_string(i) + "]";
    return s;
  };
  std::string h = old_spelling ? "time, success_rate, " : "time,success_rate,";
  const char* arrays[] = {"state.q", "state.q_d", "state.dq", "state.dq_d", "state.tau_J",
                          "state.tau_ext_hat_filtered", "cmd.q_d", "cmd.dq_d"};
  for (const char* a : arrays) h += arr(a, 7) + ",";
  h += arr("cmd.O_T_EE_d", 16) + "," + arr("cmd.O_dP_EE_d", 6) + "," + arr("cmd.tau_J_d", 7) + "\n";
  std::string body;
  for (int ms : {3600000, 3600001, 3600003}) {  // 3600002 dropped
    std::string row = std::to_string(ms) + ",1";
    const auto seven = [&](double scale) {
      // Two appends, not "," + std::to_string(...): under the test PCH GCC 12 inlines that
      // operator+ (an insert at 0 of the temporary) and warns -Wstringop-overflow on a memcpy
      // length it cannot bound, a false positive of its std::string insert.
      for (int j = 0; j < 7; ++j) {
        row += ',';
        row += std::to_string(scale * j);
      }
    };
    seven(0.1);   // q
    seven(0.1);   // q_d
    seven(0.01);  // dq
    seven(0.01);  // dq_d
    seven(1.0);   // tau_J
    seven(-0.1);  // tau_ext_hat_filtered
    seven(0.1);   // cmd q_d
    seven(0.01);  // cmd dq_d
    for (int i = 0; i < 16 + 6 + 7; ++i) row += ",0";
    body += row + "\n";
  }
  return h + body;
}

TEST_F(MappedCsv, LibfrankaLogToCsvReadsWithThePreset) {
  for (bool old : {false, true}) {
    const JointLog g = read(write("franka.csv", libfranka_csv(old)), preset("libfranka"));
    ASSERT_EQ(g.size(), 3);
    EXPECT_EQ(g.dof(), 7);
    EXPECT_EQ(g.t()[0], 3600.0);  // ms since robot start, kept (origin: keep), in s
    EXPECT_EQ(g.t()[1], 3600001 * 1e-3);
    EXPECT_EQ(g.t()[2], 3600003 * 1e-3);  // the dropped packet is a gap, not an error
    EXPECT_EQ(g.q()(2, 3), 0.3);
    EXPECT_EQ(g.samples[Channel::dq](0, 6), 0.06);
    EXPECT_EQ(g.samples[Channel::tau_J](1, 5), 5.0);
    EXPECT_EQ(g.samples[Channel::tau_ext](0, 2), 0.2);  // the preset flips libfranka's sign
    EXPECT_FALSE(g.layout.has_state);
    EXPECT_EQ(g.meta.robot, "panda");
    EXPECT_EQ(g.meta.extra.at(kColumnMapKey), column_preset("libfranka")->to_yaml());
    EXPECT_EQ(g.meta.extra.count(kTimeOriginKey), 0u);
  }
}

TEST_F(MappedCsv, WithoutAMapTheHeaderNamesThePreset) {
  const std::string msg = error_of(write("franka.csv", libfranka_csv(false)), nullptr);
  EXPECT_NE(msg.find("row 1: 87 unknown columns 'time', 'success_rate', 'state.q[0]'"),
            std::string::npos)
      << msg;
  EXPECT_NE(msg.find("the header has the layout of the column preset 'libfranka': read it with "
                     "--columns libfranka"),
            std::string::npos)
      << msg;
}

TEST_F(MappedCsv, HandWrittenLoggerInNanosecondsDegreesAndTheOtherSign) {
  auto map = std::make_shared<ColumnMap>();
  map->name = "logger";
  map->time_column = "time_ns";
  map->time_unit = TimeUnit::ns;
  map->angle_unit = AngleUnit::deg;
  map->channels[static_cast<int>(Channel::q)] = ChannelColumns{"panda_joint{j}_position", 1, 1.0};
  map->channels[static_cast<int>(Channel::dq)] = ChannelColumns{"panda_joint{j}_velocity", 1, 1.0};
  map->channels[static_cast<int>(Channel::tau_ext)] =
      ChannelColumns{"tau_ext_hat_filtered_{j}", 0, -1.0};
  map->validate();
  const fs::path p = write(
      "logger.csv",
      "time_ns,panda_joint1_position,panda_joint2_position,panda_joint1_velocity,"
      "panda_joint2_velocity,tau_ext_hat_filtered_0,tau_ext_hat_filtered_1\n"
      "1702800000000000000,90,-45,0,180,1.5,-2\n"
      "1702800000001000123,90,-45,0,180,1.5,-2\n");
  const JointLog g = read(p, map);
  ASSERT_EQ(g.size(), 2);
  EXPECT_EQ(g.t()[0], 0.0);              // an epoch time: relative to the first sample
  EXPECT_EQ(g.t()[1], 1000123 * 1e-9);   // exact: the integer difference, then scaled
  EXPECT_EQ(g.q()(0, 0), 90 * (std::numbers::pi / 180.0));
  EXPECT_EQ(g.q()(0, 1), -45 * (std::numbers::pi / 180.0));
  EXPECT_EQ(g.samples[Channel::dq](1, 1), 180 * (std::numbers::pi / 180.0));
  EXPECT_EQ(g.samples[Channel::tau_ext](0, 0), -1.5);
  EXPECT_EQ(g.samples[Channel::tau_ext](0, 1), 2.0);
  EXPECT_EQ(g.meta.extra.at(kTimeOriginKey), "1702800000000000000 ns");
  EXPECT_EQ(g.meta.robot, "");
}

TEST_F(MappedCsv, RobotModeBecomesTheStateColumn) {
  auto map = std::make_shared<ColumnMap>(*column_preset("franka_ros"));
  std::string h = "%time,field.header.seq,field.header.stamp,field.header.frame_id";
  for (const char* f : {"q", "dq", "tau_J", "tau_ext_hat_filtered"}) {
    for (int j = 0; j < 7; ++j) h += std::string(",field.") + f + std::to_string(j);
  }
  h += ",field.robot_mode,field.m_ee\n";
  const auto row = [](long long ns, int mode) {
    std::string r = std::to_string(ns + 250000) + ",0," + std::to_string(ns) + ",";
    for (int i = 0; i < 28; ++i) r += ",0.5";
    return r + "," + std::to_string(mode) + ",0.73\n";
  };
  const long long t0 = 1702800000000000000;
  const JointLog g = read(write("fr.csv", h + row(t0, 1) + row(t0 + 1000000, 3) + row(t0 + 2000000, 4)), map);
  ASSERT_TRUE(g.layout.has_state);
  EXPECT_EQ(g.samples.state[0], static_cast<int>(BehaviorState::locked));
  EXPECT_EQ(g.samples.state[1], static_cast<int>(BehaviorState::force_free));
  EXPECT_EQ(g.samples.state[2], static_cast<int>(BehaviorState::emergency_stop));
  EXPECT_EQ(g.t()[2], 0.002);
  const std::string msg =
      error_of(write("bad.csv", h + row(t0, 1) + row(t0 + 1000000, 9)), map);
  EXPECT_NE(msg.find("row 3, column 'field.robot_mode': state value '9' is not in the column map "
                     "'franka_ros' (it maps 0, 1, 2, 3, 4, 5, 6)"),
            std::string::npos)
      << msg;
}

TEST_F(MappedCsv, AnHdf5LogRefusesAMap) {
  const fs::path p = dir_ / "x.h5";
  JointLog g;
  g.meta.name = "x";
  g.meta.dof = 1;
  g.layout.dof = 1;
  g.layout.set_channel(Channel::tau_ext, true);
  g.samples.resize(g.layout, 2);
  g.samples.t << 0.0, 0.001;
  g.samples[Channel::q].setZero();
  g.samples[Channel::dq].setZero();
  g.samples[Channel::tau_ext].setZero();
  write_hdf5(p, std::span<const JointLog>(&g, 1));
  ReadOptions o;
  o.columns = preset("libfranka");
  try {
    (void)read_log({p, "x", Format::hdf5}, o);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("a column map applies to CSV logs in another layout"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace dteach::log
