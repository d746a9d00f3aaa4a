// log::PlanConvert / log::Convert: which logs go to which files, what is refused (with the exact
// located message) before anything is written, and that CSV -> HDF5 -> CSV gives the same bytes.
#include "dteach/log/convert.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "dteach/core/error.hpp"
#include "dteach/log/io.hpp"

namespace dteach::log {
namespace {

namespace fs = std::filesystem;

class ConvertTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("dteach_convert_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "in");
    // Two CSV logs, 3 and 2 samples, one joint; b has one label, so a labels sidecar.
    write(dir_ / "in/a.csv",
          "# robot: panda\nt,q1,dq1,tau_J1\n0,0.1,0,1\n0.001,0.2,0,2\n0.002,0.3,0,3\n");
    write(dir_ / "in/b.csv", "t,q1,dq1,tau_ext1\n5,1,0.5,-1\n5.25,1.5,0.5,-2\n");
    write(dir_ / "in/b.labels.csv", "kind,t_start,t_end,joint\ndouble_tap,5,5.25,1\n");
  }
  void TearDown() override { fs::remove_all(dir_); }

  static void write(const fs::path& p, const std::string& text) {
    std::ofstream f(p, std::ios::binary);
    f << text;
  }
  static std::string slurp(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    std::stringstream s;
    s << f.rdbuf();
    return s.str();
  }
  [[nodiscard]] fs::path file(const std::string& name) const { return dir_ / name; }
  [[nodiscard]] ConvertOptions options(const std::string& in, const std::string& out) const {
    ConvertOptions o;
    o.input = file(in);
    o.output = file(out);
    return o;
  }
  /// The CSV logs converted into all.h5, for the HDF5 -> CSV cases.
  [[nodiscard]] fs::path both_h5() const {
    static_cast<void>(Convert(options("in", "all.h5")));
    return file("all.h5");
  }

  fs::path dir_;
};

/// Runs `f`, expecting an exception of type E with exactly `message`.
template <class E>
void expect_refused(const std::function<void()>& f, const std::string& message) {
  try {
    f();
    ADD_FAILURE() << "no exception; expected: " << message;
  } catch (const E& e) {
    EXPECT_EQ(std::string(e.what()), message);
  } catch (const std::exception& e) {
    ADD_FAILURE() << "other exception: " << e.what() << "; expected: " << message;
  }
}

TEST_F(ConvertTest, PlanOfACsvDirectoryNamesOneHdf5FileForEveryLog) {
  const ConvertPlan plan = PlanConvert(options("in", "all.h5"));
  EXPECT_EQ(plan.from, Format::csv);
  EXPECT_EQ(plan.to, Format::hdf5);
  // Sorted directory order; the sidecar is b's labels, not a log.
  ASSERT_EQ(plan.items.size(), 2u);
  EXPECT_EQ(plan.items[0].source.file, file("in/a.csv"));
  EXPECT_EQ(plan.items[0].source.log, "a");
  EXPECT_EQ(plan.items[1].source.file, file("in/b.csv"));
  EXPECT_EQ(plan.items[1].source.log, "b");
  EXPECT_EQ(plan.items[0].target, file("all.h5"));
  EXPECT_EQ(plan.items[1].target, file("all.h5"));
  EXPECT_EQ(plan.outputs, std::vector<fs::path>{file("all.h5")});
  EXPECT_FALSE(plan.into_directory);
  // A plan writes nothing.
  EXPECT_FALSE(fs::exists(file("all.h5")));
}

TEST_F(ConvertTest, PlanOfSeveralHdf5LogsNamesACsvAndASidecarPerLogInTheDirectory) {
  const fs::path h5 = both_h5();
  const ConvertPlan plan = PlanConvert(options("all.h5", "out"));
  EXPECT_EQ(plan.from, Format::hdf5);
  EXPECT_EQ(plan.to, Format::csv);
  ASSERT_EQ(plan.items.size(), 2u);
  EXPECT_EQ(plan.items[0].source.file, h5);
  EXPECT_EQ(plan.items[0].source.log, "a");
  EXPECT_EQ(plan.items[0].target, file("out/a.csv"));
  EXPECT_EQ(plan.items[1].source.log, "b");
  EXPECT_EQ(plan.items[1].target, file("out/b.csv"));
  const std::vector<fs::path> outputs = {file("out/a.csv"), file("out/a.labels.csv"),
                                         file("out/b.csv"), file("out/b.labels.csv")};
  EXPECT_EQ(plan.outputs, outputs);
  EXPECT_TRUE(plan.into_directory);
  EXPECT_EQ(plan.directory, file("out"));
  EXPECT_FALSE(fs::exists(file("out")));  // created by Convert, not by the plan
}

TEST_F(ConvertTest, PlanOfOneSelectedLogNamesTheCsvFileItself) {
  static_cast<void>(both_h5());
  ConvertOptions o = options("all.h5", "only_b.csv");
  o.log = "b";
  const ConvertPlan plan = PlanConvert(o);
  ASSERT_EQ(plan.items.size(), 1u);
  EXPECT_EQ(plan.items[0].source.log, "b");
  EXPECT_EQ(plan.items[0].target, file("only_b.csv"));
  EXPECT_FALSE(plan.into_directory);
  EXPECT_EQ(plan.directory, dir_);
  const std::vector<fs::path> outputs = {file("only_b.csv"), file("only_b.labels.csv")};
  EXPECT_EQ(plan.outputs, outputs);
}

TEST_F(ConvertTest, CsvToHdf5ToCsvGivesTheSameLogsAndLabels) {
  const ConvertSummary to_h5 = Convert(options("in", "all.h5"));
  EXPECT_EQ(to_h5.samples, 5);  // 3 + 2 rows
  EXPECT_EQ(to_h5.non_finite, 0);
  EXPECT_EQ(to_h5.message,
            "converted 2 CSV logs (5 samples) into '" + file("all.h5").string() + "'");

  const ConvertSummary back = Convert(options("all.h5", "out"));
  EXPECT_EQ(back.samples, 5);
  EXPECT_EQ(back.message, "converted 2 HDF5 logs (5 samples) into '" + file("out").string() + "'");
  // The writer's canonical header (every metadata key, dof from the columns) over the same rows.
  EXPECT_EQ(slurp(file("out/a.csv")),
            "# robot: panda\n# dof: 1\n# nominal_rate_hz: 0\n# source:\n# schema_version: 1\n"
            "t,q1,dq1,tau_J1\n0,0.1,0,1\n0.001,0.2,0,2\n0.002,0.3,0,3\n");
  EXPECT_EQ(slurp(file("out/b.csv")),
            "# robot:\n# dof: 1\n# nominal_rate_hz: 0\n# source:\n# schema_version: 1\n"
            "t,q1,dq1,tau_ext1\n5,1,0.5,-1\n5.25,1.5,0.5,-2\n");
  EXPECT_EQ(slurp(file("out/b.labels.csv")), slurp(file("in/b.labels.csv")));
  EXPECT_FALSE(fs::exists(file("out/a.labels.csv")));  // a has no labels

  // And once more through HDF5: now every byte is the writer's, so nothing changes.
  static_cast<void>(Convert(options("out", "again.h5")));
  static_cast<void>(Convert(options("again.h5", "again")));
  for (const char* f : {"a.csv", "b.csv", "b.labels.csv"}) {
    EXPECT_EQ(slurp(file(std::string("again/") + f)), slurp(file(std::string("out/") + f))) << f;
  }
}

TEST_F(ConvertTest, NonFiniteValuesAreKeptAndCountedOnlyWhenAllowed) {
  write(file("in/a.csv"), "t,q1,dq1,tau_J1\n0,nan,0,1\n0.001,0.2,inf,2\n");
  const std::string where = "file '" + file("in/a.csv").string() + "', log 'a'";
  ConvertOptions o = options("in", "all.h5");
  expect_refused<InputError>([&] { static_cast<void>(Convert(o)); },
                             where +
                                 ", row 2, column 'q1': value is nan "
                                 "(NaN/Inf refused; pass --allow-nan to accept)");
  EXPECT_FALSE(fs::exists(file("all.h5")));
  o.allow_nan = true;
  const ConvertSummary s = Convert(o);
  EXPECT_EQ(s.non_finite, 2);  // the nan and the inf of a
  EXPECT_EQ(s.samples, 4);
}

TEST_F(ConvertTest, ABadLogFoundWhileConvertingLeavesNoOutput) {
  // The plan only lists logs; the bad row of b is found while converting, after a was written.
  write(file("in/b.csv"), "t,q1,dq1,tau_ext1\n5,1,0.5,-1\n5.25,x,0.5,-2\n");
  const ConvertPlan plan = PlanConvert(options("in", "all.h5"));
  expect_refused<InputError>(
      [&] { static_cast<void>(Convert(plan)); },
      "file '" + file("in/b.csv").string() +
          "', log 'b', row 3, column 'q1': 'x' is not a number; expected a decimal number such "
          "as 0.25, -1e-3, nan or inf");
  EXPECT_FALSE(fs::exists(file("all.h5")));
}

TEST_F(ConvertTest, RefusedPlansGiveOneLocatedLineAndWriteNothing) {
  const std::string in = file("in").string();
  expect_refused<ConfigError>([&] { static_cast<void>(PlanConvert(options("in", "all.csv"))); },
                              "output '" + file("all.csv").string() +
                                  "': converting CSV writes HDF5; name the output *.h5 or *.hdf5");

  ConvertOptions nope = options("in", "all.h5");
  nope.log = "nope";
  expect_refused<InputError>([&] { static_cast<void>(PlanConvert(nope)); },
                             "input '" + in + "': no log named 'nope' (it has 'a', 'b')");

  ConvertOptions zero = options("in", "all.h5");
  zero.block_rows = 0;
  expect_refused<ConfigError>([&] { static_cast<void>(PlanConvert(zero)); },
                              "convert option block_rows = 0: must be >= 1");

  const fs::path h5 = both_h5();
  expect_refused<ConfigError>(
      [&] { static_cast<void>(PlanConvert(options("all.h5", "one.csv"))); },
      "output '" + file("one.csv").string() +
          "': the input has 2 logs, so the output must be a directory (or select one with --log)");
  expect_refused<ConfigError>(
      [&] {
        ConvertOptions o = options("all.h5", "one.txt");
        o.log = "a";
        static_cast<void>(PlanConvert(o));
      },
      "output '" + file("one.txt").string() +
          "': converting HDF5 writes CSV; name the output *.csv or a directory");

  // An existing output needs force; the input is never an output, even with force.
  expect_refused<IoError>(
      [&] { static_cast<void>(PlanConvert(options("in", "all.h5"))); },
      "output '" + h5.string() + "' already exists; pass --force to overwrite it");
  ConvertOptions over_input = options("in", "in/b.labels.csv");  // b's sidecar is read
  over_input.force = true;
  expect_refused<IoError>([&] { static_cast<void>(PlanConvert(over_input)); },
                          "output '" + file("in/b.labels.csv").string() + "' is the input file '" +
                              file("in/b.labels.csv").string() +
                              "'; refusing to overwrite an input");
  EXPECT_EQ(slurp(file("in/b.labels.csv")), "kind,t_start,t_end,joint\ndouble_tap,5,5.25,1\n");

  // Mixed formats in one directory, and two files with a log of the same name.
  fs::copy_file(h5, file("in/c.h5"));
  expect_refused<InputError>([&] { static_cast<void>(PlanConvert(options("in", "x.h5"))); },
                             "input '" + in + "': mixes CSV and HDF5 logs ('" +
                                 file("in/a.csv").string() + "', '" + file("in/c.h5").string() +
                                 "'); convert one format at a time");
  fs::create_directory(file("twins"));
  fs::copy_file(h5, file("twins/1.h5"));
  fs::copy_file(h5, file("twins/2.h5"));
  expect_refused<InputError>(
      [&] { static_cast<void>(PlanConvert(options("twins", "twins_out"))); },
      "file '" + file("twins/2.h5").string() +
          "', log 'a': an earlier log of the input has the same name, and both would be " +
          file("twins_out/a.csv").string() + "; convert the files one at a time");
  EXPECT_FALSE(fs::exists(file("x.h5")));
  EXPECT_FALSE(fs::exists(file("twins_out")));
}

// X.h5 -> X.csv beside it: the CSV's sidecar is the HDF5 log's own sidecar (X.labels.csv), which
// the reader takes into the log and the writer writes back, so it is not refused as an input,
// with the sidecar or without, with relative or absolute paths; X.csv -> X.h5 -> X.csv keeps the
// labels byte for byte. Another output on that sidecar is still refused.
TEST_F(ConvertTest, AnHdf5LogConvertsBesideItselfUnderItsOwnStem) {
  const std::string labels = slurp(file("in/b.labels.csv"));
  static_cast<void>(Convert(options("in/b.csv", "in/b.h5")));
  ConvertOptions back = options("in/b.h5", "in/b.csv");
  expect_refused<IoError>([&] { static_cast<void>(PlanConvert(back)); },
                          "output '" + file("in/b.csv").string() +
                              "' already exists; pass --force to overwrite it");
  back.force = true;
  EXPECT_EQ(Convert(back).samples, 2);
  EXPECT_EQ(slurp(file("in/b.labels.csv")), labels);
  EXPECT_EQ(open_log(list_logs(std::vector<fs::path>{file("in/b.h5")}).at(0))->header().labels.size(),
            1u);
  ConvertOptions onto_sidecar = options("in/b.h5", "in/b.labels.csv");
  onto_sidecar.force = true;
  expect_refused<IoError>([&] { static_cast<void>(PlanConvert(onto_sidecar)); },
                          "output '" + file("in/b.labels.csv").string() + "' is the input file '" +
                              file("in/b.labels.csv").string() +
                              "'; refusing to overwrite an input");

  // No sidecar (a has no labels), run from the directory with relative names.
  fs::create_directory(file("h"));
  static_cast<void>(Convert(options("in/a.csv", "h/a.h5")));
  const fs::path cwd = fs::current_path();
  fs::current_path(file("h"));
  ConvertOptions relative;
  relative.input = "a.h5";
  relative.output = "a.csv";
  EXPECT_NO_THROW(static_cast<void>(Convert(relative)));
  fs::current_path(cwd);
  EXPECT_TRUE(fs::exists(file("h/a.csv")));
  EXPECT_FALSE(fs::exists(file("h/a.labels.csv")));
}

// A directory of HDF5 logs converted into itself: each log's own sidecar (same file read and
// written by that one log) is not refused, for every log of the plan. A sidecar one log reads and
// another log writes is refused: m/p.h5 holds log q, which reads m/p.labels.csv, and m/r.h5 holds
// log p, whose CSV's sidecar is m/p.labels.csv, so writing it would change q's labels.
TEST_F(ConvertTest, EachLogOfADirectoryKeepsItsOwnSidecarButNotAnotherLogs) {
  const std::string labels = slurp(file("in/b.labels.csv"));
  fs::create_directory(file("n"));
  static_cast<void>(Convert(options("in/a.csv", "n/a.h5")));
  static_cast<void>(Convert(options("in/b.csv", "n/b.h5")));
  fs::copy_file(file("in/b.labels.csv"), file("n/b.labels.csv"));  // b's own labels
  ConvertOptions same_dir = options("n", "n");
  same_dir.force = true;  // n/b.labels.csv exists: an output like the others
  EXPECT_EQ(Convert(same_dir).samples, 5);
  EXPECT_EQ(slurp(file("n/b.labels.csv")), labels);
  EXPECT_TRUE(fs::exists(file("n/a.csv")));
  EXPECT_FALSE(fs::exists(file("n/a.labels.csv")));  // a has no labels

  fs::create_directories(file("src"));
  fs::copy_file(file("in/a.csv"), file("src/q.csv"));
  fs::copy_file(file("in/b.csv"), file("src/p.csv"));
  fs::create_directory(file("m"));
  static_cast<void>(Convert(options("src/q.csv", "m/p.h5")));  // log q in p.h5
  static_cast<void>(Convert(options("src/p.csv", "m/r.h5")));  // log p in r.h5
  ConvertOptions crossed = options("m", "m");
  crossed.force = true;
  expect_refused<IoError>([&] { static_cast<void>(PlanConvert(crossed)); },
                          "output '" + file("m/p.labels.csv").string() + "' is the input file '" +
                              file("m/p.labels.csv").string() +
                              "'; refusing to overwrite an input");
}

// --plain: the header row alone (PlotJuggler, spreadsheets), the same samples, and dteach still
// reads it; refused for a CSV input, whose output is HDF5.
TEST_F(ConvertTest, PlainCsvHasOnlyTheHeaderRow) {
  const fs::path h5 = both_h5();
  ConvertOptions o = options("all.h5", "b.csv");
  o.log = "b";
  o.plain = true;
  static_cast<void>(Convert(PlanConvert(o)));
  // b.csv's own text (written above) without a preamble: the same header and rows.
  EXPECT_EQ(slurp(file("b.csv")), "t,q1,dq1,tau_ext1\n5,1,0.5,-1\n5.25,1.5,0.5,-2\n");
  EXPECT_EQ(slurp(file("b.labels.csv")), "kind,t_start,t_end,joint\ndouble_tap,5,5.25,1\n");
  const auto back = read_logs(std::vector<fs::path>{file("b.csv")});
  ASSERT_EQ(back.size(), 1U);
  EXPECT_EQ(back[0].size(), 2);
  o = options("in", "x.h5");
  o.plain = true;
  expect_refused<ConfigError>(
      [&] { static_cast<void>(PlanConvert(o)); },
      "convert option plain = true: a plain CSV is written from an HDF5 input; '" +
          file("in").string() + "' is CSV, converted to HDF5");
  EXPECT_FALSE(fs::exists(file("x.h5")));
}

}  // namespace
}  // namespace dteach::log
