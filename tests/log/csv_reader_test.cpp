// CSV logs, read side: hand-written files, NaN/Inf spellings, streaming in blocks, gzip logs, and
// one test per malformed data row checking that the error names the file and the place.
#include <gtest/gtest.h>
#include <zlib.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "csv_fixture.hpp"

namespace dteach::log {
namespace {

namespace fs = std::filesystem;
using namespace csv_fixture;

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

// --------------------------------------------------------------------- reading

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

// ---------------------------------------------------------- streaming and gzip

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

TEST_F(CsvTest, LineOfTheLimitWithCrlfAtTheBufferEndIsRead) {
  // The first read fills 2 MiB; a 1 MiB line starting at 1 MiB - 1 has its '\r' as the buffer's
  // last byte and its '\n' beyond. The limit counts the line without its break: read (and its
  // huge number refused as such), not "longer than 1 MiB".
  const std::size_t mib = std::size_t{1} << 20;
  const std::string header = "t,q1,dq1,tau_J1\n";
  const std::string meta = "# note: " + std::string(mib - 1 - header.size() - 9, 'a') + "\n";
  ASSERT_EQ(meta.size() + header.size(), mib - 1);
  const std::string line = std::string(mib - 6, '7') + ",2,3,4";
  ASSERT_EQ(line.size(), mib);
  expect_read_error(write("crlf.csv", meta + header + line + "\r\n"),
                    {"row 3", "column 't'", "outside the range of a double"});
}

TEST_F(CsvTest, LineLimitIsOneMebibyteWhereverTheLineEnds) {
  // A line with its break found within one read (the buffer holds a chunk and a line: 2 MiB)
  // is held to the same limit: 1.5 MiB lines were taken, as the limit said 1 MiB. A cell of
  // exactly the limit's length, less the other cells, is still read (as a number too large).
  const std::string head = "t,q1,dq1,tau_J1\n0,1,2,3\n";
  expect_read_error(write("long.csv", head + "1,2,3," + std::string(3u << 19, '7') + "\n"),
                    {"row 3", "longer than 1 MiB"});
  const std::string cell(size_t{1} << 20, '7');
  expect_read_error(write("at.csv", head + cell.substr(0, cell.size() - 6) + ",2,3,4\n"),
                    {"row 3", "column 't'", "outside the range of a double"});
}

// --------------------------------------------------------- malformed data rows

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

TEST_F(CsvTest, BadStateName) {
  expect_error("a.csv", "t,q1,dq1,tau_J1,state\n0,1,2,3,tracking\n1,1,2,3,flying\n",
               {"row 3", "column 'state'", "'flying'", "force_free"});
  expect_error("b.csv", "t,q1,dq1,tau_J1,state\n0,1,2,3,9\n", {"row 2", "'9'"});
}

TEST_F(CsvTest, CommentOrGapInsideData) {
  expect_error("a.csv", kHeader + "0,1,2,3,4,5,6\n# late: 1\n", {"row 3", "before the header"});
  expect_error("b.csv", kHeader + "0,1,2,3,4,5,6\n\n0.1,1,2,3,4,5,6\n", {"row 3", "blank line"});
}

}  // namespace
}  // namespace dteach::log
