// `dteach recognize` and `dteach report` with a calibration's per-state sets: each candidate is
// decided by the set of the state it began in (the log's state channel), as `dteach score` does;
// without a state channel the locked set, said once on stderr.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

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

/// A 2-joint 100 Hz CSV log of 6 s at rest (joint 2 alternates +-0.01 Nm: a recorded channel,
/// far below any threshold), locked but in [2, 5) s force-free (with_state), with the same
/// double tap on joint 1 at 1 s (locked) and at 3 s (force-free): 5 Nm, then 5 Nm 0.2 s later,
/// each tap 2.5, 5, 2.5 Nm over three samples. With c1 = 2 Nm and a = 0.99 (c2 = 4.95) both are
/// recognized; a force-free c1 of 6 Nm leaves the second without any candidate (its peaks never
/// exceed c1).
std::string tap_log(bool with_state) {
  std::string s = "# robot: test\n# dof: 2\n# nominal_rate_hz: 100\n";
  s += std::string("t,q1,q2,dq1,dq2,tau_ext1,tau_ext2") + (with_state ? ",state\n" : "\n");
  for (int i = 0; i <= 600; ++i) {
    double f = 0.0;
    for (int k : {100, 120, 300, 320}) {
      if (i == k) f = 5.0;
      if (i == k - 1 || i == k + 1) f = 2.5;
    }
    char row[128];
    std::snprintf(row, sizeof row, "%.2f,0,0,0,0,%g,%g", 0.01 * i, f, i % 2 ? 0.01 : -0.01);
    s += row;
    if (with_state) s += i >= 200 && i < 500 ? ",force_free" : ",locked";
    s += "\n";
  }
  return s;
}

class RecognizeSetsCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("dteach-recognize-sets-" + std::string(::testing::UnitTest::GetInstance()
                                                       ->current_test_info()
                                                       ->name()) +
            "-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "plain");
    write_file(dir_ / "log.csv", tap_log(true));
    write_file(dir_ / "plain" / "a.csv", tap_log(false));
    write_file(dir_ / "plain" / "b.csv", tap_log(false));
    write_file(dir_ / "base.yaml", "recognizer:\n  c1: [2, 2]\n  a: 0.99\n");
    write_file(dir_ / "sets.yaml",
               "recognizer:\n  c1: [2, 2]\n  a: 0.99\n  force_free:\n    c1: [6, 6]\n");
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  [[nodiscard]] Outcome dteach(const std::string& args) const {
    const fs::path out = dir_ / "stdout.txt";
    const fs::path err = dir_ / "stderr.txt";
    const std::string cmd = "cd '" + dir_.string() + "' && '" + std::string(DTEACH_EXE) + "' " +
                            args + " >'" + out.string() + "' 2>'" + err.string() + "'";
    const int status = std::system(cmd.c_str());
    Outcome r;
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = read_file(out);
    r.err = read_file(err);
    return r;
  }

  [[nodiscard]] json events_of(const std::string& args) const {
    const Outcome r = dteach(args + " --json -");
    EXPECT_EQ(r.code, 0) << r.err;
    return json::parse(r.out);
  }

  fs::path dir_;
};

TEST_F(RecognizeSetsCli, TheForceFreeSetDropsExactlyTheForceFreeTap) {
  const json base = events_of("recognize log.csv --params base.yaml");
  const json& be = base.at("logs").at(0).at("events");
  ASSERT_EQ(be.size(), 2u);
  EXPECT_EQ(be[0].at("outcome"), "recognized");
  EXPECT_EQ(be[1].at("outcome"), "recognized");
  EXPECT_NEAR(be[0].at("t_start").get<double>(), 0.99, 1e-12);  // locked
  EXPECT_NEAR(be[1].at("t_start").get<double>(), 2.99, 1e-12);  // force-free
  EXPECT_FALSE(base.contains("params_force_free"));
  EXPECT_FALSE(base.at("logs").at(0).contains("per_state"));

  const Outcome r = dteach("recognize log.csv --params sets.yaml --json -");
  ASSERT_EQ(r.code, 0) << r.err;
  // The log has a state channel: no note; stderr has the text report, as without --json -.
  EXPECT_EQ(r.err, dteach("recognize log.csv --params sets.yaml").out);
  const json sets = json::parse(r.out);
  const json& se = sets.at("logs").at(0).at("events");
  ASSERT_EQ(se.size(), 1u);
  EXPECT_EQ(se[0], be[0]);  // the locked-state event, field for field
  EXPECT_EQ(sets.at("params"), base.at("params"));
  EXPECT_EQ(sets.at("params_force_free").at("c1"), json::array({6, 6}));
  EXPECT_EQ(sets.at("logs").at(0).at("per_state"), true);

  // The text list says which sets decided; the CSV has the one event.
  const Outcome text = dteach("recognize log.csv --params sets.yaml");
  EXPECT_NE(text.out.find("candidates: 1, recognized 1,"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("params: per-state sets: candidates that began in force_free decided "
                          "by the recognizer.force_free set"),
            std::string::npos)
      << text.out;
  const Outcome csv = dteach("recognize log.csv --params sets.yaml --csv -");
  EXPECT_EQ(std::count(csv.out.begin(), csv.out.end(), '\n'), 2) << csv.out;  // header + 1
}

TEST_F(RecognizeSetsCli, WithoutAStateChannelTheLockedSetAndOneNote) {
  const Outcome r = dteach("recognize plain --params sets.yaml --json -");
  ASSERT_EQ(r.code, 0) << r.err;
  // Both logs keep both taps (the locked set, c1 2 Nm); one note for the two logs.
  const json doc = json::parse(r.out);
  ASSERT_EQ(doc.at("logs").size(), 2u);
  for (const json& l : doc.at("logs")) {
    EXPECT_EQ(l.at("events").size(), 2u);
    EXPECT_EQ(l.at("per_state"), false);
  }
  // The note, then the text report (on stderr: stdout has the JSON).
  EXPECT_EQ(r.err,
            "dteach: note: per-state sets: 2 of 2 logs have no state channel (first: file "
            "'plain/a.csv', log 'a'); they are recognized with the locked set (the base map with "
            "its locked: overrides) alone\n" +
                dteach("recognize plain --params sets.yaml").out);
  // Without per-state sets nothing is said.
  EXPECT_EQ(dteach("recognize plain --params base.yaml").err, "");
}

TEST_F(RecognizeSetsCli, ReportRecognizesPerStateToo) {
  const Outcome base = dteach("report log.csv --params base.yaml -o base.html");
  ASSERT_EQ(base.code, 0) << base.err;
  EXPECT_NE(base.out.find(" 2 candidates,"), std::string::npos) << base.out;
  const Outcome sets = dteach("report log.csv --params sets.yaml -o sets.html");
  ASSERT_EQ(sets.code, 0) << sets.err;
  EXPECT_NE(sets.out.find(" 1 candidates,"), std::string::npos) << sets.out;
  EXPECT_EQ(sets.err, "");
  // The page's score names the force-free set (schema dteach.report/2, the score's JSON).
  const std::string html = read_file(dir_ / "sets.html");
  EXPECT_NE(html.find("\"params_force_free\""), std::string::npos);
  const Outcome plain = dteach("report plain --params sets.yaml -o plain.html");
  ASSERT_EQ(plain.code, 0) << plain.err;
  EXPECT_NE(plain.out.find(" 4 candidates,"), std::string::npos) << plain.out;
  EXPECT_EQ(plain.err,
            "dteach: note: per-state sets: 2 of 2 logs have no state channel (first: file "
            "'plain/a.csv', log 'a'); they are recognized with the locked set (the base map with "
            "its locked: overrides) alone\n");
}

}  // namespace
