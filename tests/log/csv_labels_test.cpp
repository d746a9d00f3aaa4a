// The `<stem>.labels.csv` sidecar of a log: its path, the round trip and the removal of a stale
// one, and one test per malformed sidecar checking that the error names the sidecar and the row.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "csv_fixture.hpp"

namespace dteach::log {
namespace {

namespace fs = std::filesystem;
using namespace csv_fixture;

TEST_F(CsvTest, LabelsPathIsStemPlusSuffix) {
  EXPECT_EQ(csv_labels_path("dir/run.csv"), fs::path("dir/run.labels.csv"));
  EXPECT_EQ(csv_labels_path("run.csv"), fs::path("run.labels.csv"));
  EXPECT_EQ(csv_labels_path("/a/b.c/x.y.csv"), fs::path("/a/b.c/x.y.labels.csv"));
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

// ------------------------------------------------------------ malformed labels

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

}  // namespace
}  // namespace dteach::log
