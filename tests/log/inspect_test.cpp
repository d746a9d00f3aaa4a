// inspect(): timing, value ranges, NaN and label counts, on logs held by an in-memory reader so
// the figures are known exactly and the test does not depend on the file formats.
#include "dteach/log/inspect.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace dteach::log {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

/// Serves a JointLog in blocks, as a file reader would. `reported_non_finite` < 0 makes it count
/// the non-finite values it hands out; otherwise it reports that fixed number (a reader that does
/// not count, or one that saw more than it delivers).
class MemoryReader final : public LogReader {
 public:
  explicit MemoryReader(JointLog log, long long reported_non_finite = -1)
      : log_(std::move(log)), reported_(reported_non_finite) {
    header_.ref = {"memory/" + log_.meta.name + ".csv", log_.meta.name, Format::csv};
    header_.meta = log_.meta;
    header_.layout = log_.layout;
    header_.samples = log_.size();
    if (log_.size() > 0) {
      header_.t_first = log_.t()[0];
      header_.t_last = log_.t()[log_.size() - 1];
    }
    header_.labels = log_.labels;
  }
  const LogHeader& header() const noexcept override { return header_; }
  LogHeader& mutable_header() noexcept { return header_; }

  bool next(SampleBlock& block, Index max_rows) override {
    EXPECT_GE(max_rows, 1);
    const Index n = std::min(max_rows, log_.size() - pos_);
    block.resize(log_.layout, n);
    block.first = pos_;
    if (n == 0) return false;
    max_block_ = std::max(max_block_, n);
    block.t = log_.t().segment(pos_, n);
    for (Channel c : kAllChannels) {
      if (!log_.layout.has_channel(c)) continue;
      block[c] = log_.samples[c].middleRows(pos_, n);
      for (Index i = 0; i < block[c].size(); ++i) {
        if (!std::isfinite(block[c].data()[i])) ++counted_;
      }
    }
    if (log_.layout.has_state) block.state = log_.samples.state.segment(pos_, n);
    pos_ += n;
    return true;
  }
  long long non_finite_count() const noexcept override {
    return reported_ < 0 ? counted_ : reported_;
  }
  Index max_block() const noexcept { return max_block_; }

 private:
  JointLog log_;
  LogHeader header_;
  Index pos_ = 0;
  long long reported_;
  long long counted_ = 0;
  Index max_block_ = 0;
};

/// A log with the given timestamps; q = sin(t + j), dq = cos(t + j), tau_ext = 0.1 * j.
JointLog make_log(const std::vector<double>& t, int dof = 2) {
  JointLog log;
  log.meta.name = "run";
  log.meta.robot = "panda";
  log.meta.dof = dof;
  log.layout.dof = dof;
  log.layout.set_channel(Channel::tau_ext, true);
  const auto n = static_cast<Index>(t.size());
  log.samples.resize(log.layout, n);
  for (Index i = 0; i < n; ++i) {
    log.samples.t[i] = t[static_cast<size_t>(i)];
    for (int j = 0; j < dof; ++j) {
      log.samples[Channel::q](i, j) = std::sin(t[static_cast<size_t>(i)] + j);
      log.samples[Channel::dq](i, j) = std::cos(t[static_cast<size_t>(i)] + j);
      log.samples[Channel::tau_ext](i, j) = 0.1 * j;
    }
  }
  return log;
}

/// Timestamps 0, dt[0], dt[0]+dt[1], ...
std::vector<double> cumulative(const std::vector<double>& dts) {
  std::vector<double> t{0.0};
  for (double d : dts) t.push_back(t.back() + d);
  return t;
}

InspectReport run(JointLog log, Index block_rows = 65536, long long reported = -1) {
  MemoryReader reader(std::move(log), reported);
  return inspect(reader, block_rows);
}

// 1/128 s is both a binary fraction (sums of it are exact) and a whole number of 100 ns ticks
// (78125), so every figure below is exact.
constexpr double kDt = 1.0 / 128.0;

TEST(Inspect, RegularLogTimingIsExact) {
  std::vector<double> t;
  for (int i = 0; i <= 1000; ++i) t.push_back(3.0 + i * kDt);
  const InspectReport r = run(make_log(t));
  EXPECT_EQ(r.header.samples, 1001);
  EXPECT_EQ(r.duration, 1000 * kDt);
  EXPECT_EQ(r.median_dt, kDt);
  EXPECT_EQ(r.rate_hz, 128.0);
  EXPECT_EQ(r.jitter_dt, 0.0);
  EXPECT_EQ(r.min_dt, kDt);
  EXPECT_EQ(r.max_dt, kDt);
  EXPECT_EQ(r.gaps, 0);
  EXPECT_EQ(r.non_finite, 0);
}

TEST(Inspect, DecimalRateIsReportedExactly) {
  // t = i * 0.01 gives dts that differ from 0.01 by a few ulps; the 100 ns quantisation of the
  // median must absorb that so a 100 Hz log reads as exactly 100 Hz.
  std::vector<double> t;
  for (int i = 0; i <= 2000; ++i) t.push_back(i * 0.01);
  const InspectReport r = run(make_log(t));
  EXPECT_EQ(r.median_dt, 0.01);
  EXPECT_EQ(r.rate_hz, 100.0);
  EXPECT_EQ(r.duration, 2000 * 0.01);
  EXPECT_EQ(r.gaps, 0);
  EXPECT_LT(r.jitter_dt, 1e-14);  // ulp(20 s) is 3.6e-15
  EXPECT_NEAR(r.min_dt, 0.01, 1e-14);
  EXPECT_NEAR(r.max_dt, 0.01, 1e-14);
}

TEST(Inspect, GapsAndJitterMatchClosedForm) {
  // 400 intervals: 393 of dt, 4 dropped-sample gaps of 2 dt, 2 of 3 dt, and one of exactly
  // 1.5 dt, which is not a gap ("dt > 1.5 x median").
  std::vector<double> dts(400, kDt);
  dts[10] = dts[50] = dts[51] = dts[300] = 2 * kDt;
  dts[120] = dts[399] = 3 * kDt;
  dts[200] = 1.5 * kDt;
  const InspectReport r = run(make_log(cumulative(dts)));
  EXPECT_EQ(r.median_dt, kDt);
  EXPECT_EQ(r.rate_hz, 128.0);
  EXPECT_EQ(r.gaps, 6);
  EXPECT_EQ(r.min_dt, kDt);
  EXPECT_EQ(r.max_dt, 3 * kDt);
  const double n = 400;
  const double sum = 393 * kDt + 4 * 2 * kDt + 2 * 3 * kDt + 1.5 * kDt;
  EXPECT_EQ(r.duration, sum);
  const double mean = sum / n;
  const double var = (393 * std::pow(kDt - mean, 2) + 4 * std::pow(2 * kDt - mean, 2) +
                      2 * std::pow(3 * kDt - mean, 2) + std::pow(1.5 * kDt - mean, 2)) /
                     n;
  EXPECT_NEAR(r.jitter_dt, std::sqrt(var), 1e-15);
  EXPECT_GT(r.jitter_dt, 0.1 * kDt);  // the gaps must register
}

TEST(Inspect, EvenCountMedianAveragesTheMiddleIntervals) {
  // Intervals alternate dt and 3 dt: the two middle ones are dt and 3 dt, median 2 dt;
  // population std is exactly dt. 3 dt = 1.5 x 2 dt is not a gap.
  std::vector<double> dts;
  for (int i = 0; i < 50; ++i) {
    dts.push_back(kDt);
    dts.push_back(3 * kDt);
  }
  const InspectReport r = run(make_log(cumulative(dts)));
  EXPECT_EQ(r.median_dt, 2 * kDt);
  EXPECT_EQ(r.rate_hz, 64.0);
  EXPECT_NEAR(r.jitter_dt, kDt, 1e-17);
  EXPECT_EQ(r.gaps, 0);
}

TEST(Inspect, OddCountMedianIsTheMiddleInterval) {
  // 3 intervals dt, 3 dt, 10 dt: median 3 dt, and 10 dt > 4.5 dt is one gap.
  const InspectReport r = run(make_log(cumulative({10 * kDt, kDt, 3 * kDt})));
  EXPECT_EQ(r.median_dt, 3 * kDt);
  EXPECT_EQ(r.gaps, 1);
  EXPECT_EQ(r.duration, 14 * kDt);
}

TEST(Inspect, RangesNaNAndLabels) {
  JointLog log = make_log(cumulative(std::vector<double>(9, kDt)), 3);
  log.layout.set_channel(Channel::tau_J, true);
  log.samples.resize(log.layout, 10);  // resize keeps nothing: refill every channel
  for (Index i = 0; i < 10; ++i) {
    log.samples.t[i] = static_cast<double>(i) * kDt;
    const double x = static_cast<double>(i);
    log.samples[Channel::q].row(i) << x, -x, 0.5;
    log.samples[Channel::dq].row(i) << 2 * x, 1.0, -3.0;
    log.samples[Channel::tau_J].row(i) << x - 4, kNaN, 1.0;
    log.samples[Channel::tau_ext].row(i) << 0.0, 0.0, 7.0;
  }
  // Non-finite values are counted and kept out of the ranges; joint 2 of tau_J has none finite.
  log.samples[Channel::q](3, 0) = kInf;
  log.samples[Channel::q](9, 0) = kNaN;  // the maximum would otherwise be 9
  log.samples[Channel::dq](0, 2) = -kInf;
  log.labels = {{LabelKind::double_tap, 0.0, 0.01, 4},
                {LabelKind::push, 0.02, 0.03, 2},
                {LabelKind::double_tap, 0.03, 0.05, 4},
                {LabelKind::noise, 0.0, 0.07, 0}};
  const InspectReport r = run(log);

  ASSERT_EQ(r.ranges[static_cast<size_t>(Channel::q)].size(), 3u);
  const auto& q = r.ranges[static_cast<size_t>(Channel::q)];
  EXPECT_EQ(q[0].min, 0.0);
  EXPECT_EQ(q[0].max, 8.0);
  EXPECT_EQ(q[1].min, -9.0);
  EXPECT_EQ(q[1].max, 0.0);
  EXPECT_EQ(q[2].min, 0.5);
  EXPECT_EQ(q[2].max, 0.5);
  const auto& dq = r.ranges[static_cast<size_t>(Channel::dq)];
  EXPECT_EQ(dq[0].max, 18.0);
  EXPECT_EQ(dq[2].min, -3.0);
  const auto& tau_j = r.ranges[static_cast<size_t>(Channel::tau_J)];
  EXPECT_EQ(tau_j[0].min, -4.0);
  EXPECT_EQ(tau_j[0].max, 5.0);
  EXPECT_TRUE(std::isnan(tau_j[1].min) && std::isnan(tau_j[1].max));
  EXPECT_EQ(r.ranges[static_cast<size_t>(Channel::tau_ext)][2].max, 7.0);
  EXPECT_TRUE(r.ranges[static_cast<size_t>(Channel::tau_ext_true)].empty());

  EXPECT_EQ(r.non_finite, 10 + 3);
  EXPECT_EQ(r.label_counts[static_cast<size_t>(LabelKind::double_tap)], 2);
  EXPECT_EQ(r.label_counts[static_cast<size_t>(LabelKind::push)], 1);
  EXPECT_EQ(r.label_counts[static_cast<size_t>(LabelKind::noise)], 1);
  EXPECT_EQ(r.label_counts[static_cast<size_t>(LabelKind::single_tap)], 0);

  // The text names the essentials and marks the joint without finite values.
  const std::string text = to_text(r);
  EXPECT_NE(text.find("samples     10"), std::string::npos) << text;
  EXPECT_NE(text.find("NaN/Inf     13"), std::string::npos) << text;
  EXPECT_NE(text.find("labels      4 (double_tap 2, push 1, noise 1)"), std::string::npos) << text;
  EXPECT_NE(text.find("channels    q dq tau_J tau_ext\n"), std::string::npos) << text;
  EXPECT_NE(text.find("n/a"), std::string::npos) << text;
  EXPECT_NE(text.find("0 .. 8"), std::string::npos) << text;
}

TEST(Inspect, NonFiniteCountCombinesReaderAndOwnCount) {
  JointLog log = make_log(cumulative(std::vector<double>(4, kDt)));
  log.samples[Channel::dq](2, 1) = kNaN;
  log.samples[Channel::tau_ext](4, 0) = kInf;
  EXPECT_EQ(run(log, 65536, -1).non_finite, 2);  // reader counts the same values: not doubled
  EXPECT_EQ(run(log, 65536, 0).non_finite, 2);   // reader that does not count
  EXPECT_EQ(run(log, 65536, 5).non_finite, 5);   // reader saw values it did not hand out
}

void expect_same(const InspectReport& a, const InspectReport& b, Index block_rows) {
  SCOPED_TRACE("block_rows " + std::to_string(block_rows));
  // Bit-identical, not merely close: the pass must not depend on where blocks split.
  auto same = [](double x, double y) { return std::memcmp(&x, &y, sizeof x) == 0; };
  EXPECT_TRUE(same(a.duration, b.duration));
  EXPECT_TRUE(same(a.median_dt, b.median_dt));
  EXPECT_TRUE(same(a.rate_hz, b.rate_hz));
  EXPECT_TRUE(same(a.jitter_dt, b.jitter_dt));
  EXPECT_TRUE(same(a.min_dt, b.min_dt));
  EXPECT_TRUE(same(a.max_dt, b.max_dt));
  EXPECT_EQ(a.gaps, b.gaps);
  EXPECT_EQ(a.non_finite, b.non_finite);
  EXPECT_EQ(a.label_counts, b.label_counts);
  for (size_t c = 0; c < a.ranges.size(); ++c) {
    ASSERT_EQ(a.ranges[c].size(), b.ranges[c].size());
    for (size_t j = 0; j < a.ranges[c].size(); ++j) {
      EXPECT_TRUE(same(a.ranges[c][j].min, b.ranges[c][j].min));
      EXPECT_TRUE(same(a.ranges[c][j].max, b.ranges[c][j].max));
    }
  }
  EXPECT_EQ(to_text(a), to_text(b));
  EXPECT_EQ(to_json({a}), to_json({b}));
}

TEST(Inspect, BlockSizeDoesNotChangeTheResult) {
  // Irregular intervals (deterministic pseudo-random jitter, a few gaps) and some NaNs.
  std::vector<double> dts;
  std::uint32_t s = 12345;
  for (int i = 0; i < 2500; ++i) {
    s = s * 1664525u + 1013904223u;
    const double jitter = (static_cast<double>(s >> 8) / 16777216.0 - 0.5) * 2e-4;
    dts.push_back(i % 500 == 7 ? 0.05 : 0.01 + jitter);
  }
  JointLog log = make_log(cumulative(dts), 7);
  log.samples[Channel::q](1234, 3) = kNaN;
  log.samples[Channel::tau_ext](2, 6) = kInf;
  log.labels = {{LabelKind::push, 1.0, 2.0, 2}};

  std::vector<InspectReport> reports;
  for (Index b : {Index{1}, Index{3}, Index{1000}}) {
    MemoryReader reader(log);
    reports.push_back(inspect(reader, b));
    EXPECT_EQ(reader.max_block(), std::min<Index>(b, 2501));  // blocks really were that size
  }
  EXPECT_EQ(reports[0].gaps, 5);
  EXPECT_EQ(reports[0].non_finite, 2);
  EXPECT_NEAR(reports[0].median_dt, 0.01, 1e-5);
  expect_same(reports[0], reports[1], 3);
  expect_same(reports[0], reports[2], 1000);
}

TEST(Inspect, ManyDistinctIntervalsStayAccurate) {
  // 200000 distinct 100 ns ticks (dt = 1 ms + k x 100 ns, k a permutation of 0..199999) exceed
  // the histogram's bin cap, so bins merge; the median must stay within a few ticks.
  const int n = 200000;
  std::vector<double> dts(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    const long long k = (static_cast<long long>(i) * 7919) % n;  // 7919 is prime: a permutation
    dts[static_cast<size_t>(i)] = 1e-3 + static_cast<double>(k) * 1e-7;
  }
  const InspectReport r = run(make_log(cumulative(dts), 1));
  const double exact_median = 1e-3 + 99999.5e-7;
  EXPECT_NEAR(r.median_dt, exact_median, 4e-7);
  EXPECT_NEAR(r.min_dt, 1e-3, 1e-12);
  EXPECT_NEAR(r.max_dt, 1e-3 + 199999e-7, 1e-12);
  // dt > 1.5 x median <=> k > 154999.25: 45000 intervals, give or take the merged bins at the edge.
  EXPECT_NEAR(static_cast<double>(r.gaps), 45000.0, 8.0);
}

TEST(Inspect, ShortLogs) {
  const InspectReport one = run(make_log({2.5}));
  EXPECT_EQ(one.header.samples, 1);
  EXPECT_EQ(one.duration, 0.0);
  EXPECT_EQ(one.median_dt, 0.0);
  EXPECT_EQ(one.rate_hz, 0.0);
  EXPECT_EQ(one.gaps, 0);
  EXPECT_NE(to_text(one).find("n/a (fewer than 2 samples)"), std::string::npos);
  const InspectReport two = run(make_log({1.0, 1.0 + kDt}));
  EXPECT_EQ(two.median_dt, kDt);
  EXPECT_EQ(two.duration, kDt);
}

TEST(Inspect, RefusesBadReadersAndArguments) {
  JointLog log = make_log(cumulative(std::vector<double>(5, kDt)));
  {
    MemoryReader reader(log);
    EXPECT_THROW((void)inspect(reader, 0), ConfigError);
  }
  {
    MemoryReader reader(log);
    reader.mutable_header().samples = 7;  // header and data disagree
    try {
      (void)inspect(reader, 2);
      ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("memory/run.csv"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("7"), std::string::npos) << e.what();
    }
  }
  {
    JointLog bad = log;
    bad.samples.t[3] = bad.samples.t[2];
    MemoryReader reader(bad);
    EXPECT_THROW((void)inspect(reader, 2), InputError);
  }
}

TEST(Inspect, JsonHasStableKeysAndExactNumbers) {
  std::vector<double> dts(100, kDt);
  dts[40] = 4 * kDt;
  JointLog log = make_log(cumulative(dts), 2);
  log.samples[Channel::tau_ext](5, 1) = kNaN;
  log.samples[Channel::tau_ext].col(0).setConstant(kNaN);  // no finite value: null range
  log.labels = {{LabelKind::single_tap, 0.1, 0.2, 1}};
  log.meta.source = "unit test";
  log.meta.extra["operator"] = "alice";
  std::vector<InspectReport> reports{run(log), run(make_log({0.0, 0.5, 1.0}))};
  const auto j = nlohmann::json::parse(to_json(reports));
  ASSERT_TRUE(j.is_array());
  ASSERT_EQ(j.size(), 2u);
  const auto& o = j[0];
  EXPECT_EQ(o.at("file"), "memory/run.csv");
  EXPECT_EQ(o.at("log"), "run");
  EXPECT_EQ(o.at("format"), "csv");
  EXPECT_EQ(o.at("robot"), "panda");
  EXPECT_EQ(o.at("source"), "unit test");
  EXPECT_EQ(o.at("metadata").at("operator"), "alice");
  EXPECT_EQ(o.at("dof"), 2);
  EXPECT_EQ(o.at("samples"), 101);
  EXPECT_EQ(o.at("duration_s").get<double>(), 103 * kDt);
  EXPECT_EQ(o.at("median_dt_s").get<double>(), kDt);
  EXPECT_EQ(o.at("rate_hz").get<double>(), 128.0);
  EXPECT_EQ(o.at("max_dt_s").get<double>(), 4 * kDt);
  EXPECT_EQ(o.at("gaps"), 1);
  EXPECT_EQ(o.at("non_finite"), 102);
  EXPECT_EQ(o.at("channels"), nlohmann::json({"q", "dq", "tau_ext"}));
  EXPECT_EQ(o.at("has_state"), false);
  EXPECT_TRUE(o.at("ranges").at("tau_ext")[0].at("min").is_null());
  EXPECT_EQ(o.at("ranges").at("tau_ext")[1].at("max").get<double>(), 0.1);
  EXPECT_EQ(o.at("ranges").at("q").size(), 2u);
  EXPECT_EQ(o.at("labels").size(), static_cast<size_t>(kLabelKindCount));
  EXPECT_EQ(o.at("labels").at("single_tap"), 1);
  EXPECT_EQ(o.at("labels").at("double_tap"), 0);
  EXPECT_EQ(o.at("label_total"), 1);
  EXPECT_EQ(j[1].at("rate_hz").get<double>(), 2.0);
  for (const char* key :
       {"t_first_s", "t_last_s", "jitter_dt_s", "min_dt_s", "nominal_rate_hz", "schema_version"}) {
    EXPECT_TRUE(o.contains(key)) << key;
  }
}

}  // namespace
}  // namespace dteach::log
