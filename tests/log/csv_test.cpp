// CSV interchange: reading hand-written files, bit-exact write/read round trips, streaming, and
// one test per malformed input checking that the error names the file and the place.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <zlib.h>

#include "dteach/core/error.hpp"
#include "dteach/log/io.hpp"

namespace dteach::log {
namespace {

namespace fs = std::filesystem;

class CsvTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("dteach_csv_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path write(const std::string& name, const std::string& text) const {
    const fs::path p = dir_ / name;
    std::ofstream f(p, std::ios::binary);
    f << text;
    return p;
  }
  static std::string slurp(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    std::stringstream s;
    s << f.rdbuf();
    return s.str();
  }
  static LogRef ref(const fs::path& p) {
    const bool gz = p.extension() == ".gz";  // run.csv.gz is the log 'run'
    return {p, gz ? p.stem().stem().string() : p.stem().string(), Format::csv};
  }
  /// NaN/Inf values the reader counted once it has read the whole log (the count is "so far").
  static long long non_finite_after_reading(const fs::path& p) {
    auto reader = open_log(ref(p), ReadOptions{.allow_nan = true});
    SampleBlock b;
    while (reader->next(b, 2)) {
    }
    return reader->non_finite_count();
  }
  static JointLog read(const fs::path& p, bool allow_nan = false) {
    return read_log(ref(p), ReadOptions{.allow_nan = allow_nan});
  }
  size_t entries() const {
    return static_cast<size_t>(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()));
  }

  /// Writes `name` with `text`, reads it and expects an InputError naming the file and every
  /// fragment.
  void expect_error(const std::string& name, const std::string& text,
                    std::initializer_list<std::string> fragments, bool allow_nan = false) {
    expect_read_error(write(name, text), fragments, allow_nan);
  }
  static void expect_read_error(const fs::path& p, std::initializer_list<std::string> fragments,
                                bool allow_nan = false) {
    expect_message(p, p.filename().string(), fragments, allow_nan);
  }
  /// Errors in the sidecar name the sidecar, not the log.
  static void expect_labels_error(const fs::path& p, std::initializer_list<std::string> fragments) {
    expect_message(p, csv_labels_path(p).filename().string(), fragments, false);
  }
  static void expect_message(const fs::path& p, const std::string& file_name,
                             std::initializer_list<std::string> fragments, bool allow_nan) {
    try {
      (void)read(p, allow_nan);
      ADD_FAILURE() << "no InputError for " << p;
    } catch (const InputError& e) {
      const std::string msg = e.what();
      EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
      EXPECT_NE(msg.find("file '"), std::string::npos) << msg;
      EXPECT_NE(msg.find(file_name + "'"), std::string::npos) << msg;
      for (const auto& f : fragments) {
        EXPECT_NE(msg.find(f), std::string::npos) << "'" << f << "' not in: " << msg;
      }
    }
  }

  fs::path dir_;
};

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// Gzips `from` into `to` with zlib (as gzip(1) would), optionally keeping only the first
/// `keep` bytes of the compressed file (a truncated download).
void gzip_file(const fs::path& from, const fs::path& to, long long keep = -1) {
  std::ifstream in(from, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  const std::string s = text.str();
  gzFile gz = gzopen(to.c_str(), "wb6");
  ASSERT_NE(gz, nullptr);
  ASSERT_EQ(gzwrite(gz, s.data(), static_cast<unsigned>(s.size())), static_cast<int>(s.size()));
  ASSERT_EQ(gzclose(gz), Z_OK);
  if (keep >= 0) fs::resize_file(to, static_cast<std::uintmax_t>(keep));
}

/// Reads the whole log in blocks of `block_rows` and returns the first InputError's message
/// ("" when none).
std::string stream_error(const LogRef& ref, Index block_rows) {
  try {
    auto reader = open_log(ref);
    SampleBlock b;
    while (reader->next(b, block_rows)) {
    }
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

template <class M>
void expect_same_bits(const M& a, const M& b, const char* what) {
  ASSERT_EQ(a.rows(), b.rows()) << what;
  ASSERT_EQ(a.cols(), b.cols()) << what;
  ASSERT_EQ(std::memcmp(a.data(), b.data(), static_cast<size_t>(a.size()) * sizeof(double)), 0)
      << what;
}

JointLog make_log(int dof, Index n, bool with_state = true) {
  JointLog log;
  log.meta.name = "run";
  log.meta.robot = "panda";
  log.meta.dof = dof;
  log.meta.nominal_rate_hz = 1000.0;
  log.meta.source = "csv_test";
  log.layout.dof = dof;
  log.layout.set_channel(Channel::tau_J, true);
  log.layout.set_channel(Channel::tau_ext, true);
  log.layout.has_state = with_state;
  log.samples.resize(log.layout, n);
  for (Index i = 0; i < n; ++i) {
    log.samples.t[i] = 0.001 * static_cast<double>(i);
    for (Channel c : kAllChannels) {
      if (!log.layout.has_channel(c)) continue;
      for (int j = 0; j < dof; ++j) {
        log.samples[c](i, j) = static_cast<double>(static_cast<int>(c) * 100 + j) + 0.5 * static_cast<double>(i);
      }
    }
    if (with_state) log.samples.state[i] = static_cast<int>(i % kBehaviorStateCount);
  }
  return log;
}

// ---------------------------------------------------------------- reading

TEST_F(CsvTest, ReadsHandWrittenSpreadsheetFile) {
  const fs::path p = write(
      "arm.csv",
      "\xEF\xBB\xBF# robot: panda\r\n"
      "# dof: 2\r\n"
      "#nominal_rate_hz:500\r\n"
      "# source: hand written\r\n"
      "# schema_version: 1\r\n"
      "# operator: alice  \r\n"
      "# a comment without a key, so not metadata\r\n"
      "\r\n"
      "state, dq2,t,q2 ,tau_ext1,q1, dq1 ,tau_ext2\r\n"
      "force_free,0.5,0,-1.25,1e-3,0.125,-0.5,-2.5E+2\r\n"
      "3, 1 ,0.002,+4,NaN0x,0,0,0\r\n");
  // Row 11 has "NaN0x" in tau_ext1: not a number; fix it and read the real thing.
  expect_read_error(p, {"row 11", "column 'tau_ext1'", "'NaN0x'"});
  std::string text = slurp(p);
  text.replace(text.find("NaN0x"), 5, "7");
  text += "done,2,0.004,3,8,1,2,-inf\r\n";
  write("arm.csv", text);
  write("arm.labels.csv", "t_end,kind,joint,t_start\r\n0.002,double_tap,,0\r\n0.004, push ,2,0.001\r\n");

  const JointLog log = read(p, /*allow_nan=*/true);
  EXPECT_EQ(log.meta.name, "arm");
  EXPECT_EQ(log.meta.robot, "panda");
  EXPECT_EQ(log.meta.dof, 2);
  EXPECT_EQ(log.meta.nominal_rate_hz, 500.0);
  EXPECT_EQ(log.meta.source, "hand written");
  EXPECT_EQ(log.meta.schema_version, 1);
  EXPECT_EQ(log.meta.extra, (std::map<std::string, std::string>{{"operator", "alice"}}));
  EXPECT_EQ(log.dof(), 2);
  EXPECT_TRUE(log.layout.has_channel(Channel::tau_ext));
  EXPECT_FALSE(log.layout.has_channel(Channel::tau_J));
  EXPECT_FALSE(log.layout.has_channel(Channel::tau_ext_true));
  ASSERT_TRUE(log.layout.has_state);
  ASSERT_EQ(log.size(), 3);
  EXPECT_EQ(log.t()[0], 0.0);
  EXPECT_EQ(log.t()[1], 0.002);
  EXPECT_EQ(log.t()[2], 0.004);
  EXPECT_EQ(log.q()(0, 0), 0.125);
  EXPECT_EQ(log.q()(0, 1), -1.25);
  EXPECT_EQ(log.q()(1, 1), 4.0);
  EXPECT_EQ(log.q()(2, 0), 1.0);
  EXPECT_EQ(log.dq()(0, 0), -0.5);
  EXPECT_EQ(log.dq()(0, 1), 0.5);
  EXPECT_EQ(log.dq()(1, 1), 1.0);
  EXPECT_EQ(log.tau_ext()(0, 0), 1e-3);
  EXPECT_EQ(log.tau_ext()(0, 1), -250.0);
  EXPECT_EQ(log.tau_ext()(1, 0), 7.0);
  EXPECT_EQ(log.tau_ext()(2, 1), -std::numeric_limits<double>::infinity());
  EXPECT_EQ(log.tau_J().rows(), 0);
  EXPECT_EQ(log.samples.state[0], static_cast<int>(BehaviorState::force_free));
  EXPECT_EQ(log.samples.state[1], static_cast<int>(BehaviorState::compliant));
  EXPECT_EQ(log.samples.state[2], static_cast<int>(BehaviorState::done));
  ASSERT_EQ(log.labels.size(), 2u);
  EXPECT_EQ(log.labels[0], (Label{LabelKind::double_tap, 0.0, 0.002, 0}));
  EXPECT_EQ(log.labels[1], (Label{LabelKind::push, 0.001, 0.004, 2}));

  auto reader = open_log(ref(p), ReadOptions{.allow_nan = true});
  EXPECT_EQ(reader->header().samples, 3);
  EXPECT_EQ(reader->header().t_first, 0.0);
  EXPECT_EQ(reader->header().t_last, 0.004);
  EXPECT_EQ(reader->header().labels, log.labels);
  EXPECT_EQ(non_finite_after_reading(p), 1);
}

TEST_F(CsvTest, AcceptsNanAndInfSpellingsCaseInsensitively) {
  const fs::path p = write("n.csv", "t,q1,dq1,tau_J1\n0,nan,NaN,INF\n1,-inf,Inf,-Infinity\n");
  const JointLog log = read(p, true);
  EXPECT_TRUE(std::isnan(log.q()(0, 0)));
  EXPECT_TRUE(std::isnan(log.dq()(0, 0)));
  EXPECT_EQ(log.tau_J()(0, 0), std::numeric_limits<double>::infinity());
  EXPECT_EQ(log.q()(1, 0), -std::numeric_limits<double>::infinity());
  EXPECT_EQ(log.dq()(1, 0), std::numeric_limits<double>::infinity());
  EXPECT_EQ(log.tau_J()(1, 0), -std::numeric_limits<double>::infinity());
  EXPECT_EQ(non_finite_after_reading(p), 6);
}

TEST_F(CsvTest, TrailingBlankLinesAreAccepted) {
  const JointLog log = read(write("b.csv", "t,q1,dq1,tau_J1\n0,1,2,3\n\n  \n"));
  EXPECT_EQ(log.size(), 1);
}

TEST_F(CsvTest, ManyShortRowsAfterALongFirstRow) {
  // Row storage is sized from the first row's length; short rows after a long one outgrow it.
  std::string text = "t,q1,dq1,tau_J1\n0.000000000000000000000000000000000000000000001,"
                     "1.00000000000000000000000000000000000000000000,2.000000000000000000000000,"
                     "3.000000000000000000000000000000000000000000000\n";
  constexpr int kRows = 3000;
  for (int i = 1; i < kRows; ++i) text += std::to_string(i) + "," + std::to_string(i % 7) + ",2,3\n";
  const JointLog log = read(write("grow.csv", text));
  ASSERT_EQ(log.size(), kRows);
  EXPECT_EQ(log.t()[0], 1e-45);
  for (int i = 1; i < kRows; ++i) {
    ASSERT_EQ(log.t()[i], static_cast<double>(i));
    ASSERT_EQ(log.q()(i, 0), static_cast<double>(i % 7));
  }
  EXPECT_EQ(log.tau_J()(kRows - 1, 0), 3.0);
}

TEST_F(CsvTest, LabelsPathIsStemPlusSuffix) {
  EXPECT_EQ(csv_labels_path("dir/run.csv"), fs::path("dir/run.labels.csv"));
  EXPECT_EQ(csv_labels_path("run.csv"), fs::path("run.labels.csv"));
  EXPECT_EQ(csv_labels_path("/a/b.c/x.y.csv"), fs::path("/a/b.c/x.y.labels.csv"));
}

// ---------------------------------------------------------------- round trips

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

TEST_F(CsvTest, LabelsRoundTripAndStaleSidecarIsRemoved) {
  JointLog log = make_log(2, 50);
  log.labels = {{LabelKind::double_tap, 0.001, 0.0105, 1},
                {LabelKind::noise, 0.0, 0.049, 0},
                {LabelKind::pseudo_double_tap, 1.0 / 30.0, 0.04, 2}};
  const fs::path p = dir_ / "lab.csv";
  write_csv(p, log);
  ASSERT_TRUE(fs::exists(dir_ / "lab.labels.csv"));
  EXPECT_EQ(read(p).labels, log.labels);

  log.labels.clear();
  write_csv(p, log);
  EXPECT_FALSE(fs::exists(dir_ / "lab.labels.csv"));
  EXPECT_TRUE(read(p).labels.empty());
  EXPECT_EQ(entries(), 1u);
}

TEST_F(CsvTest, StreamingBlocksGiveTheSameData) {
  const JointLog log = make_log(3, 10);
  const fs::path p = dir_ / "s.csv";
  write_csv(p, log);
  const JointLog whole = read(p);
  for (Index block_rows : {Index{1}, Index{3}, Index{10}, Index{25}}) {
    SCOPED_TRACE(block_rows);
    auto reader = open_log(ref(p));
    ASSERT_EQ(reader->header().samples, 10);
    SampleBlock b;
    Index seen = 0;
    while (reader->next(b, block_rows)) {
      ASSERT_EQ(b.first, seen);
      ASSERT_LE(b.rows(), block_rows);
      ASSERT_GT(b.rows(), 0);
      EXPECT_EQ(b.t, whole.t().segment(seen, b.rows()));
      for (Channel c : kAllChannels) {
        if (!whole.layout.has_channel(c)) {
          EXPECT_EQ(b[c].rows(), 0);
          continue;
        }
        EXPECT_EQ(b[c], whole.samples[c].middleRows(seen, b.rows())) << channel_name(c);
      }
      EXPECT_EQ(b.state, whole.samples.state.segment(seen, b.rows()));
      seen += b.rows();
    }
    EXPECT_EQ(seen, 10);
    EXPECT_EQ(b.rows(), 0);
    EXPECT_FALSE(reader->next(b, block_rows));
  }
  auto reader = open_log(ref(p));
  SampleBlock b;
  EXPECT_THROW(reader->next(b, 0), ConfigError);
}

TEST_F(CsvTest, GzipLogReadsLikeThePlainOne) {
  JointLog log = make_log(3, 5000);
  log.labels = {{LabelKind::double_tap, 0.5, 0.75, 2}};
  write_csv(dir_ / "plain.csv", log);
  gzip_file(dir_ / "plain.csv", dir_ / "run.csv.gz");
  fs::copy_file(dir_ / "plain.labels.csv", dir_ / "run.labels.csv");
  EXPECT_EQ(csv_labels_path(dir_ / "run.csv.gz"), dir_ / "run.labels.csv");
  ASSERT_LT(fs::file_size(dir_ / "run.csv.gz"), fs::file_size(dir_ / "plain.csv"));

  const std::vector<fs::path> paths{dir_};
  const std::vector<LogRef> refs = list_logs(paths);
  ASSERT_EQ(refs.size(), 2u);  // plain.csv and run.csv.gz; sidecars are not logs
  EXPECT_EQ(refs[1].file, dir_ / "run.csv.gz");
  EXPECT_EQ(refs[1].log, "run");
  EXPECT_EQ(refs[1].format, Format::csv);
  EXPECT_EQ(detect_format(dir_ / "run.csv.gz"), Format::csv);

  const JointLog plain = read(dir_ / "plain.csv");
  for (Index block_rows : {Index{7}, Index{4096}}) {
    SCOPED_TRACE(block_rows);
    auto reader = open_log(refs[1]);
    EXPECT_EQ(reader->header().meta.name, "run");
    EXPECT_EQ(reader->header().samples, 5000);
    EXPECT_EQ(reader->header().labels, log.labels);
    SampleBlock b;
    Index seen = 0;
    while (reader->next(b, block_rows)) {
      expect_same_bits(b.t, Eigen::VectorXd(plain.t().segment(seen, b.rows())), "t");
      for (Channel c : kAllChannels) {
        if (!plain.layout.has_channel(c)) continue;
        expect_same_bits(b[c], SampleMatrix(plain.samples[c].middleRows(seen, b.rows())),
                         std::string(channel_name(c)).c_str());
      }
      EXPECT_EQ(b.state, plain.samples.state.segment(seen, b.rows()));
      seen += b.rows();
    }
    EXPECT_EQ(seen, 5000);
  }
}

TEST_F(CsvTest, TruncatedOrCorruptGzipIsRefused) {
  write_csv(dir_ / "plain.csv", make_log(3, 20000));
  gzip_file(dir_ / "plain.csv", dir_ / "cut.csv.gz");
  const auto size = static_cast<long long>(fs::file_size(dir_ / "cut.csv.gz"));
  gzip_file(dir_ / "plain.csv", dir_ / "cut.csv.gz", size / 2);
  expect_read_error(dir_ / "cut.csv.gz", {"log 'cut', row ", "gzip data is truncated"});
  // A flipped byte in the deflate data or the CRC.
  gzip_file(dir_ / "plain.csv", dir_ / "bad.csv.gz");
  {
    std::fstream f(dir_ / "bad.csv.gz", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(size - 6);
    f.put('\x5a');
  }
  expect_read_error(dir_ / "bad.csv.gz", {"log 'bad': gzip data is corrupt (zlib: incorrect data check)"});
}

TEST_F(CsvTest, BadCellLateInALongFileNamesItsRowAndColumn) {
  // Three million rows: the bad cell is in a block long after the first, found while streaming.
  constexpr long long kRows = 3'000'100;
  constexpr long long kBadRow = 3'000'001;  // file line: the header is line 1
  std::string text = "t,q1,dq1,tau_J1\n";
  text.reserve(static_cast<size_t>(kRows) * 24);
  for (long long i = 0; i < kRows; ++i) {
    const long long row = i + 2;
    text += std::to_string(i);
    text += row == kBadRow ? ",1,2x5,3\n" : ",1,2.5,3\n";
  }
  const fs::path p = write("long.csv", text);
  text.clear();
  text.shrink_to_fit();
  for (Index block_rows : {Index{4096}, Index{65536}}) {
    SCOPED_TRACE(block_rows);
    const std::string msg = stream_error(ref(p), block_rows);
    EXPECT_NE(msg.find("long.csv', log 'long', row 3000001, column 'dq1': '2x5' is not a number"),
              std::string::npos)
        << msg;
  }
  expect_read_error(p, {"row 3000001", "column 'dq1'", "'2x5'"});
}

TEST_F(CsvTest, FirstErrorInFileOrderWhateverTheBlockSize) {
  // Row 6 goes back in time, row 9 has a bad cell: whichever block each falls in, row 6 is
  // reported, as when the whole file was parsed before validation.
  std::string text = "t,q1,dq1,tau_J1\n";
  const std::vector<std::string> t = {"0", "1", "2", "3", "2.5", "5", "6", "x", "8", "9"};
  for (const auto& v : t) text += v == "x" ? "7,1,oops,3\n" : v + ",1,2,3\n";
  const fs::path p = write("order.csv", text);
  for (Index block_rows : {Index{1}, Index{2}, Index{3}, Index{7}, Index{100}}) {
    SCOPED_TRACE(block_rows);
    const std::string msg = stream_error(ref(p), block_rows);
    EXPECT_NE(msg.find("row 6, column 't'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("strictly increasing"), std::string::npos) << msg;
  }
}

TEST_F(CsvTest, FileTruncatedMidLineIsRefused) {
  JointLog log = make_log(2, 3000);
  write_csv(dir_ / "whole.csv", log);
  std::string text = slurp(dir_ / "whole.csv");
  // Cut inside the last row's third cell: the row lacks cells and a line break.
  const size_t last = text.rfind('\n', text.size() - 2) + 1;
  const size_t cut = text.find(',', text.find(',', last) + 1) + 2;
  const fs::path p = write("cut.csv", text.substr(0, cut));
  const std::string row = "row " + std::to_string(2999 + 7);  // 5 metadata lines, the header
  expect_read_error(p, {row, "cells, expected 10", "the file ends inside this row (truncated?)"});
  // The same cut with a line break is a short row, not a truncation.
  write("cut.csv", text.substr(0, cut) + "\n");
  try {
    (void)read(p);
    ADD_FAILURE() << "short row accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
}

TEST_F(CsvTest, LineWithoutBreakBeyondTheLimitIsRefused) {
  // A file that is not CSV may have no line breaks at all: the reader stops at 1 MiB per line
  // instead of buffering the file.
  const fs::path p = write("blob.csv", "t,q1,dq1,tau_J1\n" + std::string(3u << 20, '7'));
  expect_read_error(p, {"row 2", "longer than 1 MiB"});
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

// ---------------------------------------------------------------- malformed logs

const std::string kHeader = "t,q1,q2,dq1,dq2,tau_J1,tau_J2\n";  // line 1

TEST_F(CsvTest, MissingTimeColumn) {
  expect_error("a.csv", "q1,dq1,tau_J1\n1,2,3\n", {"row 1", "column 't'", "missing column"});
}

TEST_F(CsvTest, MissingDqColumns) {
  expect_error("a.csv", "# dof: 2\nt,q1,q2,tau_J1,tau_J2\n0,1,2,3,4\n",
               {"row 2", "dq1..dq2", "q and dq are required"});
}

TEST_F(CsvTest, NoTorqueColumn) {
  expect_error("a.csv", "t,q1,dq1,tau_ext_true1\n0,1,2,3\n",
               {"row 1", "no torque columns", "tau_J1", "tau_ext1"});
}

TEST_F(CsvTest, UnknownColumn) {
  expect_error("a.csv", "t,q1,dq1,tau_J1,torque1\n0,1,2,3,4\n",
               {"row 1", "column 'torque1'", "unknown column", "expected t, q1..qN"});
  expect_error("b.csv", "t,q1,dq1,tau_J1,q01\n0,1,2,3,4\n", {"column 'q01'", "unknown column"});
}

TEST_F(CsvTest, DuplicateColumn) {
  expect_error("a.csv", "t,q1,dq1,tau_J1, q1 \n0,1,2,3,4\n",
               {"row 1", "column 'q1'", "duplicate column", "cells 2 and 5"});
  expect_error("b.csv", "t,q1,dq1,tau_J1,t\n0,1,2,3,4\n", {"column 't'", "duplicate"});
}

TEST_F(CsvTest, JointCountsDisagree) {
  std::string header = "t";
  for (int j = 1; j <= 7; ++j) header += ",q" + std::to_string(j) + ",tau_J" + std::to_string(j);
  for (int j = 1; j <= 6; ++j) header += ",dq" + std::to_string(j);
  expect_error("a.csv", header + "\n", {"row 1", "q has 7 joints", "dq has 6"});
}

TEST_F(CsvTest, MissingJointIndex) {
  expect_error("a.csv", "t,q1,q2,q4,dq1,dq2,dq3,dq4,tau_J1,tau_J2,tau_J3,tau_J4\n",
               {"row 1", "column 'q3'", "missing column", "q1..q4"});
}

TEST_F(CsvTest, TooManyJoints) {
  expect_error("a.csv", "t,q17\n", {"column 'q17'", "maximum of 16"});
}

TEST_F(CsvTest, NonNumericCell) {
  expect_error("a.csv", kHeader + "0,1,2,3,4,5,6\n0.1,1,2,abc,4,5,6\n",
               {"row 3", "column 'dq1'", "'abc'", "not a number"});
  expect_error("b.csv", kHeader + "0,1,2,,4,5,6\n", {"row 2", "column 'dq1'", "''"});
  expect_error("c.csv", kHeader + "0,1,2,1e999,4,5,6\n", {"row 2", "column 'dq1'", "range"});
}

TEST_F(CsvTest, ShortRow) {
  expect_error("a.csv", kHeader + "0,1,2,3,4,5,6\n0.1,1,2,3\n",
               {"row 3", "has 4 cells, expected 7"});
}

TEST_F(CsvTest, LongRow) {
  expect_error("a.csv", kHeader + "0,1,2,3,4,5,6,7,8\n", {"row 2", "has 9 cells, expected 7"});
}

TEST_F(CsvTest, NanRefusedUnlessAllowed) {
  const std::string text = "# robot: x\n" + kHeader + "0,1,2,3,4,5,6\n0.1,1,2,3,nan,5,6\n";
  expect_error("a.csv", text, {"row 4", "column 'dq2'", "NaN/Inf refused"});
  const fs::path p = write("b.csv", text);
  EXPECT_EQ(non_finite_after_reading(p), 1);
  EXPECT_TRUE(std::isnan(read(p, true).dq()(1, 1)));
}

TEST_F(CsvTest, NonIncreasingTimestamp) {
  expect_error("a.csv", kHeader + "0,1,2,3,4,5,6\n0.2,1,2,3,4,5,6\n0.1,1,2,3,4,5,6\n",
               {"row 4", "column 't'", "strictly increasing"});
}

TEST_F(CsvTest, DuplicateTimestamp) {
  expect_error("a.csv", kHeader + "0,1,2,3,4,5,6\n0.1,1,2,3,4,5,6\n0.1,1,2,3,4,5,6\n",
               {"row 4", "column 't'", "strictly increasing"});
}

TEST_F(CsvTest, EmptyFile) {
  expect_error("a.csv", "", {"file is empty", "expected a header row"});
  expect_error("b.csv", "# robot: x\n\n", {"no header row"});
}

TEST_F(CsvTest, HeaderOnlyFile) {
  expect_error("a.csv", "# dof: 2\n" + kHeader, {"row 2", "no data rows"});
}

TEST_F(CsvTest, BadStateName) {
  expect_error("a.csv", "t,q1,dq1,tau_J1,state\n0,1,2,3,tracking\n1,1,2,3,flying\n",
               {"row 3", "column 'state'", "'flying'", "force_free"});
  expect_error("b.csv", "t,q1,dq1,tau_J1,state\n0,1,2,3,9\n", {"row 2", "'9'"});
}

TEST_F(CsvTest, MetadataDofDisagreesWithColumns) {
  expect_error("a.csv", "# dof: 7\n" + kHeader + "0,1,2,3,4,5,6\n",
               {"row 2", "metadata says dof 7", "2 joints"});
}

TEST_F(CsvTest, BadNumericMetadata) {
  expect_error("a.csv", "# robot: x\n# dof: abc\n" + kHeader + "0,1,2,3,4,5,6\n",
               {"row 2", "'dof'", "'abc'"});
  expect_error("a0.csv", "# dof: 0\n" + kHeader + "0,1,2,3,4,5,6\n", {"row 1", "'dof'", "'0'"});
  expect_error("b.csv", "# nominal_rate_hz: -3\n" + kHeader + "0,1,2,3,4,5,6\n",
               {"row 1", "'nominal_rate_hz'", "'-3'"});
  expect_error("c.csv", "# schema_version: 2\n" + kHeader + "0,1,2,3,4,5,6\n",
               {"row 1", "'schema_version'", "expected 1..1"});
  expect_error("d.csv", "# dof: 2\n# dof: 2\n" + kHeader, {"row 2", "given twice", "row 1"});
}

TEST_F(CsvTest, CommentOrGapInsideData) {
  expect_error("a.csv", kHeader + "0,1,2,3,4,5,6\n# late: 1\n", {"row 3", "before the header"});
  expect_error("b.csv", kHeader + "0,1,2,3,4,5,6\n\n0.1,1,2,3,4,5,6\n", {"row 3", "blank line"});
}

// ---------------------------------------------------------------- malformed labels

const std::string kSmallLog = kHeader + "0,1,2,3,4,5,6\n1,1,2,3,4,5,6\n2,1,2,3,4,5,6\n";

TEST_F(CsvTest, LabelOutsideTimeRange) {
  const fs::path p = write("r.csv", kSmallLog);
  write("r.labels.csv", "kind,t_start,t_end,joint\nnoise,0,1,\npush,1.5,2.5,1\n");
  expect_labels_error(p, {"log 'r'", "row 3", "label 2", "outside the log's time range [0, 2]"});
}

TEST_F(CsvTest, LabelEndBeforeStart) {
  const fs::path p = write("r.csv", kSmallLog);
  write("r.labels.csv", "joint,kind,t_end,t_start\n1,push,0.5,1.0\n");
  expect_labels_error(p, {"row 2", "label 1", "t_end < t_start"});
  // A gap between label rows is refused like one between data rows.
  write("r.labels.csv", "joint,kind,t_end,t_start\n\n1,push,1.5,1.0\n");
  expect_labels_error(p, {"row 2", "blank line"});
}

TEST_F(CsvTest, UnknownLabelKind) {
  const fs::path p = write("r.csv", kSmallLog);
  write("r.labels.csv", "kind,t_start,t_end,joint\ndouble_tap,0,1,\ntriple_tap,0,1,\n");
  expect_labels_error(p, {"row 3", "column 'kind'", "'triple_tap'", "double_tap, single_tap"});
}

TEST_F(CsvTest, BadLabelHeaderAndCells) {
  const fs::path p = write("r.csv", kSmallLog);
  write("r.labels.csv", "kind,t_start,t_end\npush,0,1\n");
  expect_labels_error(p, {"row 1", "column 'joint'", "missing column"});
  write("r.labels.csv", "kind,t_start,t_end,joint,note\n");
  expect_labels_error(p, {"row 1", "column 'note'", "unknown column"});
  write("r.labels.csv", "kind,t_start,kind,joint\n");
  expect_labels_error(p, {"row 1", "column 'kind'", "duplicate"});
  write("r.labels.csv", "");
  expect_labels_error(p, {"no header row"});
  write("r.labels.csv", "kind,t_start,t_end,joint\npush,0,1,0\n");
  expect_labels_error(p, {"row 2", "column 'joint'", "'0'"});
  write("r.labels.csv", "kind,t_start,t_end,joint\npush,0,1,3\n");
  expect_labels_error(p, {"row 2", "joint 3 is outside 1..2"});
  write("r.labels.csv", "kind,t_start,t_end,joint\npush,0,x,1\n");
  expect_labels_error(p, {"row 2", "column 't_end'", "'x'"});
  write("r.labels.csv", "kind,t_start,t_end,joint\npush,0,1\n");
  expect_labels_error(p, {"row 2", "has 3 cells, expected 4"});
  // With the sidecar fixed the log reads.
  write("r.labels.csv", "kind,t_start,t_end,joint\r\npush,0,1,2\r\n");
  EXPECT_EQ(read(p).labels, (std::vector<Label>{{LabelKind::push, 0.0, 1.0, 2}}));
}

// ---------------------------------------------------------------- writer failures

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
