// CSV logs, write side: bit-exact write/read round trips, the canonical header, the streaming
// writer, and writes that fail leaving no partial file.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "csv_fixture.hpp"

namespace dteach::log {
namespace {

namespace fs = std::filesystem;
using namespace csv_fixture;

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// ----------------------------------------------------------------- round trips

TEST_F(CsvTest, WriteReadRoundTripIsBitExact) {
  constexpr int kDof = 3;
  constexpr Index kRows = 400;
  JointLog log = make_log(kDof, kRows);
  log.layout.set_channel(Channel::tau_ext_true, true);
  log.samples.resize(log.layout, kRows);
  const std::vector<double> special = {0.1,
                                       1.0 / 3.0,
                                       1e-310,
                                       -0.0,
                                       0.0,
                                       1.7976931348623157e308,
                                       -1.7976931348623157e308,
                                       std::numeric_limits<double>::denorm_min(),
                                       std::numeric_limits<double>::min(),
                                       std::numeric_limits<double>::epsilon(),
                                       123456789.123456789,
                                       -2.5e-17};
  std::mt19937_64 rng(20240611);
  // Random bit patterns cover every exponent; non-finite ones are redrawn.
  auto random_double = [&rng] {
    for (;;) {
      const std::uint64_t bits = rng();
      double d = 0.0;
      std::memcpy(&d, &bits, sizeof d);
      if (std::isfinite(d)) return d;
    }
  };
  size_t k = 0;
  double t = -5.0;
  std::uniform_real_distribution<double> step(1e-9, 0.01);
  for (Index i = 0; i < kRows; ++i) {
    t += step(rng);
    log.samples.t[i] = t;
    for (Channel c : kAllChannels) {
      for (int j = 0; j < kDof; ++j) {
        log.samples[c](i, j) = k < special.size() ? special[k] : random_double();
        ++k;
      }
    }
    log.samples.state[i] = static_cast<int>(rng() % kBehaviorStateCount);
  }
  // Row 0 holds the special values, in channel then joint order.
  ASSERT_TRUE(same_bits(log.q()(0, 0), 0.1));
  ASSERT_TRUE(same_bits(log.dq()(0, 0), -0.0));

  const fs::path p = dir_ / "run.csv";
  write_csv(p, log);
  EXPECT_EQ(entries(), 1u);  // no labels -> no sidecar, no temp left behind
  const JointLog back = read(p);
  ASSERT_EQ(back.layout, log.layout);
  expect_same_bits(back.samples.t, log.samples.t, "t");
  for (Channel c : kAllChannels) {
    expect_same_bits(back.samples[c], log.samples[c], std::string(channel_name(c)).c_str());
  }
  EXPECT_EQ(back.samples.state, log.samples.state);
  EXPECT_TRUE(std::signbit(back.dq()(0, 0)));  // -0.0 kept its sign
  EXPECT_EQ(back.q()(0, 2), 1e-310);
  EXPECT_EQ(back.tau_J()(0, 0), -1.7976931348623157e308);

  // Writing what was read gives the same bytes: the format is a fixed point.
  write_csv(dir_ / "again.csv", back);
  EXPECT_EQ(slurp(dir_ / "again.csv"), slurp(p));
}

TEST_F(CsvTest, WritesCanonicalHeaderAndStateNames) {
  JointLog log = make_log(2, 2);
  log.meta.extra = {{"zeta", "last"}, {"alpha", "first"}};
  const fs::path p = dir_ / "run.csv";
  write_csv(p, log);
  EXPECT_EQ(slurp(p),
            "# robot: panda\n# dof: 2\n# nominal_rate_hz: 1000\n# source: csv_test\n"
            "# schema_version: 1\n# alpha: first\n# zeta: last\n"
            "t,q1,q2,dq1,dq2,tau_J1,tau_J2,tau_ext1,tau_ext2,state\n"
            "0,0,1,100,101,200,201,300,301,closed\n"
            "0.001,0.5,1.5,100.5,101.5,200.5,201.5,300.5,301.5,locked\n");
}

TEST_F(CsvTest, NonFiniteValuesRoundTripWhenAllowed) {
  JointLog log = make_log(2, 3, false);
  log.samples[Channel::q](0, 1) = std::numeric_limits<double>::quiet_NaN();
  log.samples[Channel::dq](1, 0) = std::numeric_limits<double>::infinity();
  log.samples[Channel::tau_ext](2, 1) = -std::numeric_limits<double>::infinity();
  const fs::path p = dir_ / "nan.csv";
  write_csv(p, log);
  expect_read_error(p, {"row 7", "column 'q2'", "NaN/Inf refused"});
  const JointLog back = read(p, true);
  EXPECT_TRUE(std::isnan(back.q()(0, 1)));
  EXPECT_EQ(back.dq()(1, 0), std::numeric_limits<double>::infinity());
  EXPECT_EQ(back.tau_ext()(2, 1), -std::numeric_limits<double>::infinity());
  EXPECT_EQ(non_finite_after_reading(p), 3);
}

TEST_F(CsvTest, MetadataAndExtraRoundTrip) {
  JointLog log = make_log(4, 5);
  log.meta.nominal_rate_hz = 333.3333333333333;
  log.meta.source = "sim: seed=42, noise 0.1";  // ':' and ',' inside a value are fine
  log.meta.extra = {{"operator", "bob"}, {"session.id", "7-b"}, {"empty", ""}};
  const fs::path p = dir_ / "meta_run.csv";
  write_csv(p, log);
  const JointLog back = read(p);
  Metadata expected = log.meta;
  expected.name = "meta_run";  // the name is the file stem
  EXPECT_EQ(back.meta, expected);
}

TEST_F(CsvTest, StreamingWriterMatchesWholeLogWriter) {
  JointLog log = make_log(3, 1000);
  log.labels = {{LabelKind::push, 0.1, 0.2, 1}};
  write_csv(dir_ / "whole.csv", log);
  for (Index block_rows : {Index{1}, Index{333}}) {
    SCOPED_TRACE(block_rows);
    const fs::path p = dir_ / ("b" + std::to_string(block_rows) + ".csv");
    {
      CsvWriter writer(p, log.meta, log.layout);
      auto reader = open_memory_log(log);
      SampleBlock b;
      while (reader->next(b, block_rows)) writer.append(b);
      EXPECT_FALSE(fs::exists(p));  // nothing before commit
      writer.commit(log.labels);
    }
    EXPECT_EQ(slurp(p), slurp(dir_ / "whole.csv"));
    EXPECT_EQ(slurp(csv_labels_path(p)), slurp(dir_ / "whole.labels.csv"));
  }
  const size_t before = entries();
  {
    CsvWriter writer(dir_ / "dropped.csv", log.meta, log.layout);
    writer.append(log.samples);
  }  // destroyed before commit: nothing left
  EXPECT_EQ(entries(), before);
  // Labels are checked against the samples written.
  CsvWriter writer(dir_ / "late.csv", log.meta, log.layout);
  writer.append(log.samples);
  const std::vector<Label> outside = {{LabelKind::push, 0.1, 5.0, 1}};
  EXPECT_THROW(writer.commit(outside), InputError);
  EXPECT_FALSE(fs::exists(dir_ / "late.csv"));
}

// ------------------------------------------------------------- writer failures

TEST_F(CsvTest, WriteLeavesNoPartialFileWhenItThrows) {
  JointLog log = make_log(2, 5);
  log.samples[Channel::dq].resize(4, 2);  // one row short
  const fs::path p = dir_ / "bad.csv";
  EXPECT_THROW(write_csv(p, log), InputError);
  EXPECT_EQ(entries(), 0u);

  // An existing target is left untouched by a failing write.
  const JointLog good = make_log(2, 5);
  write_csv(p, good);
  const std::string before = slurp(p);
  EXPECT_THROW(write_csv(p, log), InputError);
  EXPECT_EQ(slurp(p), before);
  EXPECT_EQ(entries(), 1u);
}

TEST_F(CsvTest, FailureAfterTheTempFileExistsLeavesNothing) {
  // The stale-sidecar slot is a non-empty directory, so removing it fails after the log's temp
  // file was written: that temp file must go too.
  fs::create_directories(dir_ / "x.labels.csv" / "inside");
  const JointLog log = make_log(2, 5);
  EXPECT_THROW(write_csv(dir_ / "x.csv", log), IoError);
  EXPECT_FALSE(fs::exists(dir_ / "x.csv"));
  EXPECT_EQ(entries(), 1u);
}

TEST_F(CsvTest, WriteRefusesMetadataThatWouldNotReadBack) {
  JointLog log = make_log(2, 2);
  log.meta.robot = "two\nlines";
  EXPECT_THROW(write_csv(dir_ / "a.csv", log), InputError);
  log = make_log(2, 2);
  log.meta.extra = {{"dof", "3"}};
  try {
    write_csv(dir_ / "a.csv", log);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'dof'"), std::string::npos) << e.what();
  }
  log.meta.extra = {{"has space", "x"}};
  EXPECT_THROW(write_csv(dir_ / "a.csv", log), InputError);
  EXPECT_EQ(entries(), 0u);
}

}  // namespace
}  // namespace dteach::log
