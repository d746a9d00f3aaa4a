// The dteach binary end to end: what `inspect` and `convert` print, the files they write (and
// do not write), and their exit codes and one-line errors on bad input.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cfloat>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "dteach/log/io.hpp"
#include "dteach/model/model.hpp"
#include "dteach/model/kdl_workspace.hpp"

namespace {

namespace fs = std::filesystem;
using namespace dteach;
using namespace dteach::log;

struct Outcome {
  int code = -1;
  std::string out;
  std::string err;
};

std::string read_file(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

void write_file(const fs::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f << text;
}

std::string quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}
std::string quote(const fs::path& p) { return quote(p.string()); }

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream s(text);
  for (std::string l; std::getline(s, l);) lines.push_back(l);
  return lines;
}

std::string join_lines(const std::vector<std::string>& lines) {
  std::string out;
  for (const auto& l : lines) out += l + "\n";
  return out;
}

/// The header row and the sample rows of a CSV log: everything but the `#` metadata lines.
std::string data_section(const fs::path& csv) {
  std::vector<std::string> keep;
  for (auto& l : split_lines(read_file(csv))) {
    if (l.empty() || l.front() != '#') keep.push_back(l);
  }
  return join_lines(keep);
}

/// A 2-joint log at 100 Hz: t = t0 + i / 100, slow sinusoids, with labels.
JointLog make_log(const std::string& name, int n, double t0 = 0.0) {
  JointLog log;
  log.meta.name = name;
  log.meta.robot = "panda";
  log.meta.source = "cli test";
  log.meta.nominal_rate_hz = 100.0;
  log.meta.dof = 2;
  log.layout.dof = 2;
  log.layout.set_channel(Channel::tau_ext, true);
  log.samples.resize(log.layout, n);
  for (int i = 0; i < n; ++i) {
    const double t = t0 + i * 0.01;
    log.samples.t[i] = t;
    for (int j = 0; j < 2; ++j) {
      log.samples[Channel::q](i, j) = 0.5 * std::sin(t + j);
      log.samples[Channel::dq](i, j) = 0.5 * std::cos(t + j);
      log.samples[Channel::tau_ext](i, j) = 0.01 * std::sin(7.0 * t * (j + 1));
    }
  }
  const double t_end = t0 + (n - 1) * 0.01;
  log.labels = {{LabelKind::double_tap, t0, t0 + 0.3 * (t_end - t0), 2},
                {LabelKind::push, t0 + 0.5 * (t_end - t0), t_end, 1},
                {LabelKind::double_tap, t0 + 0.6 * (t_end - t0), t0 + 0.7 * (t_end - t0), 2}};
  return log;
}

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    static std::atomic<int> counter{0};
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ =
        fs::temp_directory_path() / ("dteach-cli-" + std::string(info->name()) + "-" +
                                     std::to_string(::getpid()) + "-" + std::to_string(counter++));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  [[nodiscard]] fs::path file(const std::string& name) const { return dir_ / name; }

  /// Runs `dteach <args>` with stdout and stderr captured to files outside the test directory's
  /// listing, so listing() sees only what dteach wrote.
  Outcome dteach(const std::string& args) const {
    const fs::path out = dir_.parent_path() / (dir_.filename().string() + ".stdout");
    const fs::path err = dir_.parent_path() / (dir_.filename().string() + ".stderr");
    const std::string cmd =
        quote(std::string(DTEACH_EXE)) + " " + args + " >" + quote(out) + " 2>" + quote(err);
    const int status = std::system(cmd.c_str());
    Outcome r;
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = read_file(out);
    r.err = read_file(err);
    fs::remove(out);
    fs::remove(err);
    return r;
  }

  /// Names of every file under the test directory (temporaries included).
  [[nodiscard]] std::set<std::string> listing() const {
    std::set<std::string> names;
    for (const auto& e : fs::recursive_directory_iterator(dir_)) {
      names.insert(fs::relative(e.path(), dir_).string());
    }
    return names;
  }

  /// Writes a log as CSV through the library writer, so fixtures are canonical files.
  fs::path csv(const JointLog& log) const {
    const fs::path p = file(log.meta.name + ".csv");
    write_csv(p, log);
    return p;
  }

  /// Runs a command that must fail on `culprit`: exit 2, exactly one stderr line naming it,
  /// nothing on stdout and no file created or removed.
  void expect_error(const std::string& args, const std::string& culprit) const {
    SCOPED_TRACE("dteach " + args);
    const auto before = listing();
    const Outcome r = dteach(args);
    EXPECT_EQ(r.code, 2);
    EXPECT_EQ(r.out, "");
    EXPECT_EQ(r.err.rfind("dteach: error: ", 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(r.err.empty() || r.err.back() != '\n') << r.err;
    EXPECT_NE(r.err.find(culprit), std::string::npos)
        << "error does not name " << culprit << ": " << r.err;
    EXPECT_EQ(listing(), before);
  }

  fs::path dir_;
};

// ------------------------------------------------------------------ inspect

TEST_F(Cli, VersionNamesTheProjectVersion) {
  // CMakeLists.txt: project(dteach VERSION 0.1.0); a git checkout adds its describe in brackets.
  const Outcome r = dteach("--version");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(std::regex_match(r.out, std::regex("dteach 0\\.1\\.0( \\([^)\n]+\\))?\n"))) << r.out;
  EXPECT_EQ(r.err, "");
}

TEST_F(Cli, InspectPrintsSampleCountAndRate) {
  const fs::path a = csv(make_log("arm", 201));
  const Outcome r = dteach("inspect " + quote(a));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_TRUE(std::regex_search(r.out, std::regex(R"(\n  samples +201\n)"))) << r.out;
  EXPECT_TRUE(std::regex_search(r.out, std::regex(R"(\n  rate +100 Hz \(median dt 10 ms)")))
      << r.out;
  EXPECT_TRUE(std::regex_search(r.out, std::regex(R"(\n  duration +2 s)"))) << r.out;
  EXPECT_TRUE(std::regex_search(r.out, std::regex(R"(\n  labels +3 \(double_tap 2, push 1\))")))
      << r.out;
  EXPECT_NE(r.out.find("log 'arm'"), std::string::npos) << r.out;
}

TEST_F(Cli, InspectDirectoryListsEveryLogInOrder) {
  csv(make_log("b_second", 50));
  csv(make_log("a_first", 30));
  const Outcome r = dteach("inspect " + quote(dir_));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto first = r.out.find("log 'a_first'");
  const auto second = r.out.find("log 'b_second'");
  ASSERT_NE(first, std::string::npos) << r.out;
  ASSERT_NE(second, std::string::npos) << r.out;
  EXPECT_LT(first, second);
  EXPECT_TRUE(std::regex_search(r.out, std::regex(R"(samples +30\n)"))) << r.out;
  EXPECT_TRUE(std::regex_search(r.out, std::regex(R"(samples +50\n)"))) << r.out;
}

TEST_F(Cli, InspectJsonToStdoutHasTheNumbers) {
  // 200 samples at 100 Hz with sample 100 missing: one gap of 20 ms, duration still 2 s.
  JointLog log = make_log("gappy", 201);
  JointLog g = log;
  g.samples.resize(g.layout, 200);
  for (int i = 0, k = 0; i < 201; ++i) {
    if (i == 100) continue;
    g.samples.t[k] = log.samples.t[i];
    for (Channel c : {Channel::q, Channel::dq, Channel::tau_ext})
      g.samples[c].row(k) = log.samples[c].row(i);
    ++k;
  }
  const fs::path p = csv(g);
  const Outcome r = dteach("inspect " + quote(p) + " --json -");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j.is_array());
  ASSERT_EQ(j.size(), 1u);
  const auto& o = j[0];
  EXPECT_EQ(o.at("file"), p.string());
  EXPECT_EQ(o.at("log"), "gappy");
  EXPECT_EQ(o.at("robot"), "panda");
  EXPECT_EQ(o.at("samples"), 200);
  EXPECT_EQ(o.at("dof"), 2);
  EXPECT_EQ(o.at("median_dt_s").get<double>(), 0.01);
  EXPECT_EQ(o.at("rate_hz").get<double>(), 100.0);
  EXPECT_EQ(o.at("duration_s").get<double>(), 200 * 0.01);
  EXPECT_EQ(o.at("gaps"), 1);
  EXPECT_NEAR(o.at("max_dt_s").get<double>(), 0.02, 1e-12);
  EXPECT_EQ(o.at("non_finite"), 0);
  EXPECT_EQ(o.at("labels").at("double_tap"), 2);
  EXPECT_EQ(o.at("labels").at("push"), 1);
  EXPECT_EQ(o.at("channels"), nlohmann::json({"q", "dq", "tau_ext"}));
  EXPECT_EQ(o.at("ranges").at("q").size(), 2u);
}

TEST_F(Cli, InspectJsonToFileIsTheSameAndNeverReplacesAnInput) {
  const fs::path p = csv(make_log("arm", 101));
  const Outcome to_stdout = dteach("inspect " + quote(p) + " --json -");
  ASSERT_EQ(to_stdout.code, 0) << to_stdout.err;
  const fs::path report = file("report.json");
  const Outcome to_file = dteach("inspect " + quote(p) + " --json " + quote(report));
  ASSERT_EQ(to_file.code, 0) << to_file.err;
  // The text report: on stdout beside a JSON file, on stderr when stdout has the JSON.
  EXPECT_EQ(to_file.out, dteach("inspect " + quote(p)).out);
  EXPECT_EQ(to_stdout.err, to_file.out);
  EXPECT_EQ(read_file(report), to_stdout.out);
  EXPECT_EQ(listing(), (std::set<std::string>{"arm.csv", "arm.labels.csv", "report.json"}));

  const std::string before = read_file(p);
  expect_error("inspect " + quote(p) + " --json " + quote(p), p.string());
  EXPECT_EQ(read_file(p), before);
}

TEST_F(Cli, InspectNanNeedsAllowNan) {
  JointLog log = make_log("holes", 50);
  log.samples[Channel::dq](10, 1) = std::numeric_limits<double>::quiet_NaN();
  log.samples[Channel::q](20, 0) = std::numeric_limits<double>::infinity();
  const fs::path p = csv(log);
  expect_error("inspect " + quote(p), p.string());
  const Outcome r = dteach("inspect " + quote(p) + " --allow-nan --json -");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)[0].at("non_finite"), 2);
}

// ------------------------------------------------------------------ convert

/// A log whose values only a lossless path preserves: non-terminating binary fractions,
/// subnormals, -0, extremes, and timestamps near 1.7e9 s where 1 ms is 13 significant digits.
JointLog tricky_log() {
  JointLog log = make_log("tricky", 12, 1.7e9);
  const std::vector<double> special = {0.1,
                                       1.0 / 3.0,
                                       2.0 / 3.0,
                                       -0.0,
                                       0.0,
                                       std::numeric_limits<double>::denorm_min(),
                                       -DBL_MIN / 3.0,
                                       DBL_MIN,
                                       DBL_MAX,
                                       -DBL_MAX,
                                       std::numbers::pi,
                                       1e-300,
                                       123456789.00000001,
                                       -2.5e-310};
  size_t k = 0;
  for (Channel c : {Channel::q, Channel::dq, Channel::tau_ext}) {
    auto& m = log.samples[c];
    for (Index i = 0; i < m.rows(); ++i) {
      for (Index j = 0; j < m.cols(); ++j) m(i, j) = special[k++ % special.size()];
    }
  }
  for (Index i = 0; i < log.size(); ++i)
    log.samples.t[i] = 1.7e9 + 0.001 * static_cast<double>(i) + 1e-7;
  log.meta.extra = {{"operator", "Ana"}, {"site", "lab 3"}};
  log.labels = {{LabelKind::single_tap, log.t()[1], log.t()[2], 1},
                {LabelKind::pseudo_double_tap, log.t()[3], log.t()[9], 0}};
  return log;
}

bool bit_equal(const SampleMatrix& a, const SampleMatrix& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<size_t>(a.size())) == 0;
}

TEST_F(Cli, CsvToHdf5ToCsvIsBitExact) {
  const JointLog original = tricky_log();
  const fs::path a = csv(original);
  const fs::path h5 = file("tricky.h5");
  // The values are extreme on purpose (no robot's): the sanity checks would refuse them, and
  // this test is about the format carrying every double, so it skips them.
  Outcome r = dteach("convert " + quote(a) + " -o " + quote(h5) + " --no-sanity");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out + r.err, "");
  fs::create_directory(file("back"));
  const fs::path back = file("back/tricky.csv");
  r = dteach("convert " + quote(h5) + " -o " + quote(back) + " --no-sanity");
  ASSERT_EQ(r.code, 0) << r.err;

  EXPECT_EQ(data_section(back), data_section(a));
  EXPECT_EQ(read_file(csv_labels_path(back)), read_file(csv_labels_path(a)));
  // The text above proves the round trip; the values prove the text is what we meant.
  EXPECT_NE(read_file(a).find(",-0,"), std::string::npos);
  EXPECT_NE(read_file(a).find("5e-324"), std::string::npos);
  const JointLog got = read_log({back, "tricky", Format::csv});
  ASSERT_EQ(got.size(), original.size());
  EXPECT_EQ(std::memcmp(got.t().data(), original.t().data(), sizeof(double) * 12), 0);
  for (Channel c : {Channel::q, Channel::dq, Channel::tau_ext}) {
    EXPECT_TRUE(bit_equal(got.samples[c], original.samples[c])) << channel_name(c);
  }
  EXPECT_TRUE(std::signbit(got.samples[Channel::q](1, 1)));  // special[3] = -0.0
  EXPECT_EQ(got.labels, original.labels);
  EXPECT_EQ(got.meta.robot, "panda");
  EXPECT_EQ(got.meta.source, "cli test");
  EXPECT_EQ(got.meta.extra, original.meta.extra);
  EXPECT_EQ(got.meta.nominal_rate_hz, 100.0);
}

TEST_F(Cli, NonFiniteValuesConvertWithAllowNan) {
  JointLog log = make_log("holes", 20);
  log.samples[Channel::tau_ext](3, 0) = std::numeric_limits<double>::quiet_NaN();
  log.samples[Channel::q](4, 1) = -std::numeric_limits<double>::infinity();
  const fs::path a = csv(log);
  expect_error("convert " + quote(a) + " -o " + quote(file("holes.h5")), a.string());
  Outcome r = dteach("convert " + quote(a) + " -o " + quote(file("holes.h5")) + " --allow-nan");
  ASSERT_EQ(r.code, 0) << r.err;
  r = dteach("convert " + quote(file("holes.h5")) + " -o " + quote(file("out.csv")) +
             " --allow-nan");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(data_section(file("out.csv")), data_section(a));
}

TEST_F(Cli, DirectoryOfCsvBecomesOneHdf5AndBack) {
  fs::create_directory(file("in"));
  JointLog a = make_log("alpha", 40);
  JointLog b = make_log("beta", 60, 5.0);
  write_csv(file("in/alpha.csv"), a);
  write_csv(file("in/beta.csv"), b);
  const fs::path h5 = file("both.h5");
  Outcome r = dteach("convert " + quote(file("in")) + " -o " + quote(h5));
  ASSERT_EQ(r.code, 0) << r.err;

  r = dteach("inspect " + quote(h5) + " --json -");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j.size(), 2u);
  EXPECT_EQ(j[0].at("log"), "alpha");
  EXPECT_EQ(j[0].at("samples"), 40);
  EXPECT_EQ(j[1].at("log"), "beta");
  EXPECT_EQ(j[1].at("samples"), 60);

  // Several logs need a directory (or --log); a file name is refused before anything is written.
  expect_error("convert " + quote(h5) + " -o " + quote(file("one.csv")), "one.csv");
  fs::create_directory(file("out"));
  write_file(file("out/unrelated.txt"), "kept");
  expect_error("convert " + quote(h5) + " -o " + quote(file("out/beta.csv")) + " --log nope",
               "nope");

  r = dteach("convert " + quote(h5) + " -o " + quote(file("out")));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(data_section(file("out/alpha.csv")), data_section(file("in/alpha.csv")));
  EXPECT_EQ(data_section(file("out/beta.csv")), data_section(file("in/beta.csv")));
  EXPECT_EQ(read_file(file("out/unrelated.txt")), "kept");

  // A directory that does not exist yet is created.
  r = dteach("convert " + quote(h5) + " -o " + quote(file("fresh")));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(file("fresh/alpha.csv")) && fs::exists(file("fresh/beta.csv")));

  r = dteach("convert " + quote(h5) + " --log beta -o " + quote(file("only_beta.csv")));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(data_section(file("only_beta.csv")), data_section(file("in/beta.csv")));

  // Two HDF5 files holding a log of the same name would write one CSV twice: refused.
  fs::create_directory(file("twins"));
  fs::copy_file(h5, file("twins/1.h5"));
  fs::copy_file(h5, file("twins/2.h5"));
  expect_error("convert " + quote(file("twins")) + " -o " + quote(file("twins_out")),
               file("twins/2.h5").string());
}

TEST_F(Cli, ForceIsNeededToReplaceAnOutput) {
  const fs::path a = csv(make_log("arm", 30));
  const fs::path h5 = file("arm.h5");
  ASSERT_EQ(dteach("convert " + quote(a) + " -o " + quote(h5)).code, 0);
  const std::string first = read_file(h5);

  write_csv(a, make_log("arm", 45));  // the input changes; the old output must survive a retry
  expect_error("convert " + quote(a) + " -o " + quote(h5), h5.string());
  EXPECT_EQ(read_file(h5), first);

  Outcome r = dteach("convert " + quote(a) + " -o " + quote(h5) + " --force");
  ASSERT_EQ(r.code, 0) << r.err;
  r = dteach("inspect " + quote(h5) + " --json -");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)[0].at("samples"), 45);

  // HDF5 -> CSV likewise, including into a directory.
  const fs::path out = file("out.csv");
  ASSERT_EQ(dteach("convert " + quote(h5) + " -o " + quote(out)).code, 0);
  write_file(out, "stale");
  expect_error("convert " + quote(h5) + " -o " + quote(out), out.string());
  EXPECT_EQ(read_file(out), "stale");
  r = dteach("convert " + quote(h5) + " -o " + quote(out) + " --force");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(data_section(out), data_section(a));

  fs::create_directory(file("dir"));
  write_file(file("dir/arm.csv"), "stale");
  expect_error("convert " + quote(h5) + " -o " + quote(file("dir")), "arm.csv");
  r = dteach("convert " + quote(h5) + " -o " + quote(file("dir")) + " --force");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(data_section(file("dir/arm.csv")), data_section(a));
}

// ------------------------------------------------------------------ bad input

/// Applies `edit` to the cells of the header row (row 0) and of every data row of a CSV log.
template <class Edit>
std::string edit_rows(const fs::path& csv, Edit edit) {
  std::vector<std::string> lines = split_lines(read_file(csv));
  int row = 0;
  for (auto& l : lines) {
    if (l.empty() || l.front() == '#') continue;
    std::vector<std::string> cells;
    std::stringstream s(l);
    for (std::string c; std::getline(s, c, ',');) cells.push_back(c);
    edit(row++, cells);
    l.clear();
    for (size_t k = 0; k < cells.size(); ++k) l += (k ? "," : "") + cells[k];
  }
  return join_lines(lines);
}

TEST_F(Cli, MissingColumnIsOneLineError) {
  const fs::path good = csv(make_log("good", 20));
  std::ptrdiff_t drop = -1;
  const std::string text = edit_rows(good, [&drop](int row, std::vector<std::string>& cells) {
    if (row == 0) drop = std::find(cells.begin(), cells.end(), "dq2") - cells.begin();
    ASSERT_LT(drop, static_cast<std::ptrdiff_t>(cells.size()));
    cells.erase(cells.begin() + drop);
  });
  const fs::path bad = file("nodq2.csv");
  write_file(bad, text);
  ASSERT_EQ(read_file(bad).find("dq2"), std::string::npos);
  expect_error("inspect " + quote(bad), bad.string());
  expect_error("inspect " + quote(bad), "dq2");
  expect_error("convert " + quote(bad) + " -o " + quote(file("nodq2.h5")), bad.string());
}

TEST_F(Cli, NonNumericCellIsOneLineError) {
  const fs::path good = csv(make_log("good", 20));
  const fs::path bad = file("garbage.csv");
  write_file(bad, edit_rows(good, [](int row, std::vector<std::string>& cells) {
               if (row == 6) cells[1] = "abc";  // q1 of the sixth sample
             }));
  ASSERT_NE(read_file(bad).find(",abc,"), std::string::npos);
  expect_error("inspect " + quote(bad), bad.string());
  expect_error("inspect " + quote(bad), "'abc'");
  expect_error("convert " + quote(bad) + " -o " + quote(file("garbage.h5")), bad.string());
}

TEST_F(Cli, TruncatedHdf5IsOneLineError) {
  const fs::path a = csv(make_log("arm", 3000));
  const fs::path h5 = file("arm.h5");
  ASSERT_EQ(dteach("convert " + quote(a) + " -o " + quote(h5)).code, 0);
  const std::string bytes = read_file(h5);
  ASSERT_GT(bytes.size(), 1000u);
  const fs::path cut = file("cut.h5");
  write_file(cut, bytes.substr(0, bytes.size() / 2));
  expect_error("inspect " + quote(cut), cut.string());
  expect_error("convert " + quote(cut) + " -o " + quote(file("cut.csv")), cut.string());
}

TEST_F(Cli, NonexistentInputIsOneLineError) {
  const fs::path missing = file("missing.csv");
  expect_error("inspect " + quote(missing), missing.string());
  expect_error("convert " + quote(missing) + " -o " + quote(file("missing.h5")), missing.string());
  expect_error("convert " + quote(file("missing.h5")) + " -o " + quote(file("x.csv")),
               "missing.h5");
}

TEST_F(Cli, UsageErrorsAreOneLineAndExitTwo) {
  // CLI11 reports these itself (codes 105-109 by default); main maps them to the common form.
  expect_error("inspect --no-such-flag x.csv", "--no-such-flag");
  expect_error("synth signals -o " + quote(file("x.h5")), "--seed");
  expect_error("no-such-subcommand", "no-such-subcommand");
  // An option before the subcommand's name: CLI11 said "--seed is required" of the very option
  // given; now the error names it and where it goes. Help still wins there.
  expect_error("--seed 1 synth signals -o " + quote(file("x.h5")),
               "--seed: an option goes after the subcommand it belongs to");
  expect_error("-o=" + quote(file("x.h5")) + " synth signals --seed 1",
               "an option goes after the subcommand");
  // One level down the same, naming the subcommands read so far.
  expect_error("synth --seed 1 signals -o " + quote(file("x.h5")),
               "--seed: an option goes after the subcommand it belongs to (dteach synth "
               "SUBCOMMAND --seed ...); before it only --help");
  // A misspelt subcommand is named as such, whatever follows it.
  expect_error("recognise " + quote(file("x.h5")) + " --log x", "unknown subcommand 'recognise'");
  // One level down too (it was "A subcommand is required", naming neither), and a command left
  // without its subcommand lists them.
  expect_error("synth signalz --seed 1",
               "unknown subcommand 'signalz' of 'dteach synth' (expected one of: signals, "
               "scenario, dataset, excitation)");
  expect_error("synth",
               "'dteach synth' needs a subcommand (one of: signals, scenario, dataset, "
               "excitation)");
  expect_error("synth --bogus",
               "'dteach synth' needs a subcommand before its options, not "
               "'--bogus' (one of: signals, scenario, dataset, excitation)");
  const Outcome early_version = dteach("--seed 1 --version");
  EXPECT_EQ(early_version.code, 0) << early_version.err;
  EXPECT_EQ(early_version.out.rfind("dteach ", 0), 0u) << early_version.out;
  const Outcome early_help = dteach("--seed 1 --help");
  EXPECT_EQ(early_help.code, 0) << early_help.err;
  EXPECT_NE(early_help.out.find("Subcommands:"), std::string::npos) << early_help.out;
  const Outcome help = dteach("score --help");
  EXPECT_EQ(help.code, 0);
  EXPECT_NE(help.out.find("--params"), std::string::npos) << help.out;
}

TEST_F(Cli, WriterErrorsNameTheOutputNotItsTemporary) {
  // CSV metadata cannot hold a line break: the CSV writer refuses it, on the temporary it
  // writes; the message names the output the user asked for (it named ".nl.tmp-PID-N.csv").
  JointLog log = make_log("run", 30);
  log.meta.extra["operator"] = "two\nlines";
  const fs::path h5 = file("nl.h5");
  const std::vector<JointLog> logs{log};
  write_hdf5(h5, logs);
  const fs::path out = file("nl.csv");
  expect_error("convert " + quote(h5) + " -o " + quote(out),
               "file '" + out.string() + "', log 'run': metadata 'operator'");
  const Outcome r = dteach("convert " + quote(h5) + " -o " + quote(out));
  EXPECT_EQ(r.err.find(".tmp-"), std::string::npos) << r.err;
  // estimate reads its logs into memory first; a log without tau_J is named with its file.
  const fs::path a = csv(make_log("arm", 30));
  expect_error("estimate " + quote(a) + " -o " + quote(file("e.h5")),
               "file '" + a.string() + "', log 'arm': has no tau_J channel");
}

TEST_F(Cli, ConvertNeverOverwritesItsInput) {
  const fs::path a = csv(make_log("arm", 30));
  const std::string csv_before = read_file(a);
  const std::string labels_before = read_file(csv_labels_path(a));
  // The message must be the input guard, not some later check (such as the output extension)
  // that happens to refuse the same command.
  const std::string guard = "refusing to overwrite an input";
  expect_error("convert " + quote(a) + " -o " + quote(a), a.string());
  expect_error("convert " + quote(a) + " -o " + quote(a) + " --force", guard);
  expect_error("convert " + quote(a) + " -o " + quote(csv_labels_path(a)) + " --force",
               csv_labels_path(a).string());
  expect_error("convert " + quote(a) + " -o " + quote(csv_labels_path(a)) + " --force", guard);
  // An output name that looks right but is the input through a symlink.
  fs::create_symlink(a, file("link.h5"));
  expect_error("convert " + quote(a) + " -o " + quote(file("link.h5")) + " --force", guard);
  EXPECT_TRUE(fs::is_symlink(file("link.h5")));
  fs::remove(file("link.h5"));
  EXPECT_EQ(read_file(a), csv_before);
  EXPECT_EQ(read_file(csv_labels_path(a)), labels_before);

  const fs::path h5 = file("arm.h5");
  ASSERT_EQ(dteach("convert " + quote(a) + " -o " + quote(h5)).code, 0);
  const std::string h5_before = read_file(h5);
  expect_error("convert " + quote(h5) + " -o " + quote(h5) + " --force", h5.string());
  expect_error("convert " + quote(h5) + " -o " + quote(h5) + " --force", guard);
  // Spelled differently, still the same file.
  expect_error("convert " + quote(h5) + " -o " + quote(dir_ / "." / "arm.h5") + " --force",
               "arm.h5");
  EXPECT_EQ(read_file(h5), h5_before);
}

TEST_F(Cli, WrongOutputKindIsOneLineError) {
  const fs::path a = csv(make_log("arm", 30));
  expect_error("convert " + quote(a) + " -o " + quote(file("arm.txt")), "arm.txt");
  const fs::path h5 = file("arm.h5");
  ASSERT_EQ(dteach("convert " + quote(a) + " -o " + quote(h5)).code, 0);
  expect_error("convert " + quote(h5) + " -o " + quote(file("arm.h5x")), "arm.h5x");
}

}  // namespace

// ---------------------------------------------------------------- recognize and score

namespace {
const fs::path kDemo = fs::path(DTEACH_SOURCE_DIR) / "datasets" / "demo" / "demo.csv";
const fs::path kPaper = fs::path(DTEACH_SOURCE_DIR) / "calibration" / "paper-dcra.yaml";
}  // namespace

TEST_F(Cli, RecognizeListsEveryCandidateAsCsv) {
  const Outcome r = dteach("recognize " + quote(kDemo) + " --params " + quote(kPaper) + " --csv -");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto lines = split_lines(r.out);
  ASSERT_GT(lines.size(), 1u);
  EXPECT_EQ(lines[0].rfind("file,log,outcome,reason,joint,", 0), 0u);
  // The demo log is the generator's seed 16 (datasets/README.md): two of its three double taps
  // pass Table 2, as `dteach score` below confirms against the labels.
  EXPECT_EQ(std::count_if(lines.begin(), lines.end(),
                          [](const std::string& l) { return l.find(",recognized,") != std::string::npos; }),
            2);
}

TEST_F(Cli, ScoreExitsOneWhenAThresholdFailsAndSaysWhich) {
  const Outcome pass = dteach("score " + quote(kDemo) + " --min-f1 0.5 --max-fp-per-hour 0");
  EXPECT_EQ(pass.code, 0) << pass.err;
  EXPECT_NE(pass.out.find("F1 0.800"), std::string::npos) << pass.out;
  const Outcome fail = dteach("score " + quote(kDemo) + " --min-f1 0.9");
  EXPECT_EQ(fail.code, 1);
  EXPECT_NE((fail.out + fail.err).find("FAIL: F1 0.8"), std::string::npos) << fail.out << fail.err;
  EXPECT_NE((fail.out + fail.err).find("--min-f1 0.9"), std::string::npos) << fail.out << fail.err;
}

TEST_F(Cli, RecognizeRefusesALogWithoutTauExtAndSaysHowToGetIt) {
  JointLog log = make_log("only_tau_J", 50);
  log.layout.set_channel(Channel::tau_J, true);
  log.samples[Channel::tau_J] = log.samples[Channel::tau_ext];
  log.layout.set_channel(Channel::tau_ext, false);
  log.samples[Channel::tau_ext].resize(0, 0);
  const fs::path p = csv(log);
  expect_error("recognize " + quote(p) + " --set c1=1,1", "tau_ext");
  const Outcome r = dteach("recognize " + quote(p) + " --set c1=1,1");
  EXPECT_NE(r.err.find("tau_J"), std::string::npos) << r.err;
}

TEST_F(Cli, BadRecognizerOverrideIsOneLineError) {
  expect_error("recognize " + quote(kDemo) + " --set b=1", "unknown recognizer parameter 'b'");
  expect_error("recognize " + quote(kDemo) + " --set t1=0.5", "t1 = 0.5");
  expect_error("score " + quote(kDemo) + " --set c1=1,2", "have 2 c1 thresholds but the log has 7 joints");
}

// ---------------------------------------------------------------- estimate

TEST_F(Cli, EstimateFillsTauExtFromTauJWithTheDefaultModel) {
  // A still Panda at a fixed pose whose joint torque sensors read g(q) - tau_c: the static
  // estimate g + friction(0) - tau_J must return tau_c (friction(0) = 0 for the Gaz sigmoid).
  const auto panda = model::RobotModel::panda();
  model::Workspace ws(panda);
  JointVector q(7), g(7), tau_c(7);
  q << 0.1, -0.4, 0.2, -2.0, 0.1, 1.6, 0.7;
  tau_c << 0.5, -1.0, 2.0, 0.0, 0.3, -0.2, 0.1;
  ws.gravity(q, g);
  JointLog log;
  log.meta.name = "still";
  log.meta.dof = 7;
  log.layout.dof = 7;
  log.layout.set_channel(Channel::tau_J, true);
  log.samples.resize(log.layout, 20);
  for (int i = 0; i < 20; ++i) {
    log.samples.t[i] = 0.01 * i;
    log.samples[Channel::q].row(i) = q.transpose();
    log.samples[Channel::dq].row(i).setZero();
    log.samples[Channel::tau_J].row(i) = (g - tau_c).transpose();
  }
  const fs::path in = csv(log);
  const fs::path out = file("est.csv");
  const Outcome r = dteach("estimate " + quote(in) + " --method static -o " + quote(out));
  ASSERT_EQ(r.code, 0) << r.err;
  const std::vector<fs::path> paths{out};
  const JointLog est = read_logs(paths).at(0);
  ASSERT_TRUE(est.layout.has_channel(Channel::tau_ext));
  for (int i = 0; i < 20; ++i) {
    for (int j = 0; j < 7; ++j) EXPECT_NEAR(est.tau_ext()(i, j), tau_c[j], 1e-9) << i << " " << j;
  }
  expect_error("estimate " + quote(in) + " --method static -o " + quote(in), "input");
}
