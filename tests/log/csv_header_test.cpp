// CSV logs, metadata lines and header row: one test per malformed header or metadata checking
// that the error names the file and the row.
#include <gtest/gtest.h>

#include <string>

#include "csv_fixture.hpp"

namespace dteach::log {
namespace {

namespace fs = std::filesystem;
using namespace csv_fixture;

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

TEST_F(CsvTest, EmptyFile) {
  expect_error("a.csv", "", {"file is empty", "expected a header row"});
  expect_error("b.csv", "# robot: x\n\n", {"no header row"});
}

TEST_F(CsvTest, HeaderOnlyFile) {
  expect_error("a.csv", "# dof: 2\n" + kHeader, {"row 2", "no data rows"});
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

TEST_F(CsvTest, MetadataIsUtf8) {
  // Latin-1 "Müller" (0xFC), a lone continuation byte, an overlong '/', a surrogate, a sequence
  // cut at the end: each refused at its byte (the HDF5 writer would tag them UTF-8).
  const std::string row = "0,1,2,3,4,5,6\n";
  expect_error("l.csv", "# operator: M\xFCller\n" + kHeader + row,
               {"row 1", "metadata 'operator'", "byte 0xFC at byte 2", "not UTF-8"});
  expect_error("c.csv",
               "# robot: panda\n# site: a\x80"
               "b\n" +
                   kHeader + row,
               {"row 2", "'site'", "byte 0x80 at byte 2"});
  expect_error("o.csv", "# source: \xC0\xAF\n" + kHeader + row,
               {"'source'", "byte 0xC0 at byte 1"});
  expect_error("s.csv", "# note: \xED\xA0\x80\n" + kHeader + row, {"'note'", "byte 0xED"});
  expect_error("e.csv", "# note: ab\xE2\x82\n" + kHeader + row, {"'note'", "byte 0xE2 at byte 3"});
  // Well-formed UTF-8 of every length is taken as it is.
  const fs::path p =
      write("u.csv", "# operator: M\xC3\xBCller \xE2\x82\xAC \xF0\x9F\xA4\x96\n" + kHeader + row);
  EXPECT_EQ(read(p).meta.extra.at("operator"), "M\xC3\xBCller \xE2\x82\xAC \xF0\x9F\xA4\x96");
}

}  // namespace
}  // namespace dteach::log
