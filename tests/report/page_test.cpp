// The page's data block and the recognition of teach / replay directories.
#include <gtest/gtest.h>
#include <unistd.h>
#include <zlib.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string_view>

#include "dteach/core/error.hpp"
#include "dteach/log/io.hpp"
#include "dteach/report/report.hpp"

namespace dteach::report {
namespace {

namespace fs = std::filesystem;
using log::Channel;
using log::LabelKind;

/// 20 s at 1 kHz, 7 joints, tau_ext on joint 1 only: a labelled double tap at 1 s (two 20 Nm
/// half-sines 0.2 s apart), a single -15 Nm tap at 8 s, an unlabelled double tap at 12 s, and a
/// double_tap label at 16 s with nothing in it. With the paper's Table 2 (c1 = 8 Nm on joint 1,
/// a = 0.99, t1 = 0.1 s, t2 = 0.3 s) that is: TP, rejected (timeout), FP, and an FN with no
/// candidate.
log::JointLog example() {
  log::JointLog g;
  g.meta.name = "page";
  g.meta.dof = 7;
  g.meta.nominal_rate_hz = 1000.0;
  // Neither may end the page's data block: "</script" directly, "<!--" then "<script" by leaving
  // the block's own end tag unrecognized (the page stayed blank).
  g.meta.source = "made by </script> a <!-- <script> test";
  g.layout.dof = 7;
  g.layout.set_channel(Channel::tau_ext, true);
  g.layout.has_state = true;
  const log::Index n = 20001;
  g.samples.resize(g.layout, n);
  auto pulse = [](double t, double t0, double h) {
    const double w = 0.03;
    return (t >= t0 && t <= t0 + w) ? h * std::sin(std::numbers::pi * (t - t0) / w) : 0.0;
  };
  for (log::Index i = 0; i < n; ++i) {
    const double t = 0.001 * static_cast<double>(i);
    g.samples.t[i] = t;
    for (Channel c : {Channel::q, Channel::dq, Channel::tau_ext}) g.samples[c].row(i).setZero();
    g.samples[Channel::tau_ext](i, 0) = pulse(t, 1.0, 20) + pulse(t, 1.2, 20) + pulse(t, 8.0, -15) +
                                        pulse(t, 12.0, 20) + pulse(t, 12.2, 20);
    g.samples.state[i] = static_cast<int>(t < 5 ? log::BehaviorState::locked
                                                : log::BehaviorState::force_free);
  }
  g.labels = {{LabelKind::double_tap, 1.0, 1.23, 1}, {LabelKind::single_tap, 8.0, 8.03, 1},
              {LabelKind::double_tap, 16.0, 16.3, 1}};
  return g;
}

/// A packed window's bytes: base64 decoded, then inflated (zlib), independently of the encoder.
std::vector<unsigned char> unpack_bytes(const std::string& b64) {
  std::string bin;
  std::uint32_t acc = 0;
  int bits = 0;
  for (char c : b64) {
    if (c == '=') break;
    const std::string_view abc = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    acc = (acc << 6) | static_cast<std::uint32_t>(abc.find(c));
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      bin += static_cast<char>((acc >> bits) & 0xff);
    }
  }
  std::vector<unsigned char> out(1 << 22);
  uLongf size = out.size();
  EXPECT_EQ(uncompress(out.data(), &size, reinterpret_cast<const Bytef*>(bin.data()), bin.size()), Z_OK);
  out.resize(size);
  return out;
}

/// `n` values of one column (docs/report.md, "Encoding"): varints of zigzag(delta) + 1, 0 = NaN.
std::vector<double> read_column(const std::vector<unsigned char>& b, std::size_t& pos,
                                std::size_t n, double unit) {
  std::vector<double> out;
  long long q = 0;
  for (std::size_t i = 0; i < n; ++i) {
    std::uint64_t v = 0;
    for (int shift = 0;; shift += 7) {
      const unsigned char byte = b.at(pos++);
      v |= static_cast<std::uint64_t>(byte & 0x7f) << shift;
      if (!(byte & 0x80)) break;
    }
    if (v == 0) {
      out.push_back(std::nan(""));
      continue;
    }
    const std::uint64_t z = v - 1;
    q += (z & 1) ? -static_cast<long long>((z + 1) / 2) : static_cast<long long>(z / 2);
    out.push_back(static_cast<double>(q) * unit);
  }
  return out;
}

class PageTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("dteach_report_page_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    file_ = dir_ / "page.h5";
    const log::JointLog g = example();
    log::write_hdf5(file_, std::span<const log::JointLog>(&g, 1));
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_, file_;
};

TEST_F(PageTest, DataBlockHoldsEveryCandidateScoredAndTheDecimatedSignals) {
  Options o;
  PageStats st;
  const std::string data = page_data({classify(file_)}, o, &st);
  EXPECT_EQ(data.find('<'), std::string::npos) << "a '<' in the data can end its <script>";
  const auto j = nlohmann::json::parse(data);
  EXPECT_EQ(j["schema"], "dteach.report/2");
  ASSERT_EQ(j["logs"].size(), 1U);
  const auto& L = j["logs"][0];
  EXPECT_EQ(L["source"], "made by </script> a <!-- <script> test");  // "\u003c" is '<' in JSON
  EXPECT_EQ(L["dof"], 7);
  EXPECT_TRUE(L["scored"]);
  // Candidates, in time order, with the outcome scoring gives them.
  const auto& ev = L["events"];
  ASSERT_EQ(ev.size(), 3U);
  EXPECT_EQ(ev[0]["outcome"], "tp");
  EXPECT_EQ(ev[0]["joint"], 1);
  EXPECT_NEAR(ev[0]["t_p1"].get<double>(), 1.015, 1e-9);  // the half-sine's top
  EXPECT_NEAR(ev[0]["p1"].get<double>(), 20.0, 1e-6);
  EXPECT_EQ(ev[0]["sign1"], 1);
  EXPECT_EQ(ev[1]["outcome"], "rejected");
  EXPECT_EQ(ev[1]["reason"], "timeout");
  EXPECT_EQ(ev[1]["sign1"], -1);  // drawn at -p1: the tap pushed the joint the other way
  EXPECT_TRUE(ev[1]["p2"].is_null());
  EXPECT_EQ(ev[2]["outcome"], "fp");
  EXPECT_NE(ev[0]["text"].get<std::string>().find("recognized: joint 1"), std::string::npos);
  ASSERT_EQ(L["fn"].size(), 1U);
  EXPECT_EQ(L["fn"][0][0], 16.0);
  EXPECT_EQ(L["fn"][0][3], "no_candidate");
  EXPECT_EQ(j["score"]["total"]["tp"], 1);
  EXPECT_EQ(j["score"]["total"]["fp"], 1);
  EXPECT_EQ(j["score"]["total"]["fn"], 1);
  EXPECT_EQ(st.candidates, 3);
  EXPECT_EQ(st.false_negatives, 1);
  // States as runs; labels as given.
  ASSERT_EQ(L["states"].size(), 2U);
  EXPECT_EQ(L["states"][1][1], "force_free");
  EXPECT_EQ(L["labels"].size(), 3U);

  // Signals: ||dq||, its integral, ||tau_ext||, its integral, tau_ext1..7, on one time axis.
  const auto& sig = L["sig"];
  ASSERT_EQ(sig["y"].size(), 11U);
  std::vector<double> t;
  double acc = 0;
  const double tick = std::pow(10.0, -sig["t_decimals"].get<int>());
  for (const auto& d : sig["dt"]) {
    acc += d.get<double>();
    t.push_back(sig["t0"].get<double>() + acc * tick);
  }
  // Values: delta-coded integers of 10^-d, d per series. The envelope: at most 2 rows for each
  // of the 2000 columns.
  EXPECT_LE(t.size(), 4000U);
  std::vector<std::vector<double>> y;
  for (std::size_t k = 0; k < sig["y"].size(); ++k) {
    const double unit = std::pow(10.0, -sig["y_decimals"][k].get<int>());
    double q = 0;
    y.emplace_back();
    for (const auto& d : sig["y"][k]) {
      q += d.get<double>();
      y.back().push_back(q * unit);
    }
    ASSERT_EQ(y.back().size(), t.size());
  }
  EXPECT_EQ(sig["y_decimals"][4], 1);  // 3 significant digits of the largest torque, 20 Nm
  // The full-resolution windows: +-1 s around each candidate's first peak (1.015, 8.015 and
  // 12.015 s), every sample (1 ms apart) as it is; the page shows them in place of the envelope's
  // rows in their time range, which this test does too.
  const auto& wins = sig["windows"];
  ASSERT_EQ(wins.size(), 3U);
  std::vector<double> mt;
  std::vector<std::vector<double>> my(y.size());
  std::size_t window_rows = 0, next = 0;
  for (std::size_t w = 0; w <= wins.size(); ++w) {
    const double w0 = w < wins.size() ? wins[w]["t0"].get<double>() : 1e300;
    for (; next < t.size() && t[next] < w0; ++next) {
      mt.push_back(t[next]);
      for (std::size_t k = 0; k < y.size(); ++k) my[k].push_back(y[k][next]);
    }
    if (w == wins.size()) break;
    const auto n = wins[w]["n"].get<std::size_t>();
    const auto bytes = unpack_bytes(wins[w]["z"].get<std::string>());
    std::size_t pos = 0;
    const auto ticks = read_column(bytes, pos, n, tick);
    std::vector<std::vector<double>> wy;
    for (std::size_t k = 0; k < y.size(); ++k) {
      wy.push_back(read_column(bytes, pos, n, std::pow(10.0, -sig["y_decimals"][k].get<int>())));
    }
    EXPECT_EQ(pos, bytes.size()) << "window " << w << ": every byte is a value";
    for (std::size_t i = 0; i < n; ++i) {
      mt.push_back(sig["t0"].get<double>() + ticks[i]);
      for (std::size_t k = 0; k < y.size(); ++k) my[k].push_back(wy[k][i]);
    }
    // Every sample (1 ms apart) from within 1 ms of t_p1 - 1 s to within 1 ms of t_p1 + 1 s
    // (whether a sample exactly 1 s away is in depends on the last bit of t_p1 - 1).
    const double p1 = L["events"][w]["t_p1"].get<double>();
    EXPECT_LE(mt[mt.size() - n], p1 - 0.999 + 1e-9) << "window " << w;
    EXPECT_GE(mt.back(), p1 + 0.999 - 1e-9) << "window " << w;
    for (std::size_t i = mt.size() - n + 1; i < mt.size(); ++i) {
      ASSERT_NEAR(mt[i] - mt[i - 1], 0.001, 1e-9) << "window " << w << " row " << i;
    }
    EXPECT_NEAR(mt.back(), wins[w]["t1"].get<double>(), 1e-9);
    window_rows += n;
    while (next < t.size() && t[next] <= mt.back()) ++next;
  }
  EXPECT_EQ(st.rows, static_cast<long long>(t.size() + window_rows));
  t = std::move(mt);
  y = std::move(my);
  EXPECT_LT(t.size(), 20001U);  // decimated away from the candidates
  EXPECT_NEAR(t.back(), 20.0, tick);
  // Full resolution within 1 s of each candidate's first peak (8.015 s for the single tap):
  // every millisecond of [8, 9] s is a row.
  long long in_window = 0;
  for (double x : t) in_window += (x >= 8.0 - 1e-9 && x <= 9.0 + 1e-9) ? 1 : 0;
  EXPECT_EQ(in_window, 1001);
  // Spikes survive with 3 significant digits; joints 2..7 are exactly 0.
  double hi = 0, lo = 0;
  for (double v : y[4]) {
    hi = std::max(hi, v);
    lo = std::min(lo, v);
  }
  EXPECT_NEAR(hi, 20.0, 1e-9);
  EXPECT_NEAR(lo, -15.0, 1e-9);
  for (double v : y[5]) EXPECT_EQ(v, 0.0);
  // ||tau_ext|| equals |tau_ext1| here, row by row, within the 0.1 Nm step of both panels.
  for (std::size_t i = 0; i < t.size(); ++i) ASSERT_NEAR(y[2][i], std::abs(y[4][i]), 0.05 + 1e-9);
}

TEST_F(PageTest, PageEmbedsUplotAndTheData) {
  // scripts/setup installs uPlot before every scripts/test build: without it the pages cannot draw,
  // which is a failure, not a reason to skip.
  ASSERT_TRUE(have_uplot()) << "built without uPlot: run scripts/setup and reconfigure";
  const Page page = build_page({classify(file_)}, Options{});
  EXPECT_EQ(page.stats.bytes, static_cast<long long>(page.html.size()));
  EXPECT_NE(page.html.find("uPlot " + uplot_version()), std::string::npos);
  EXPECT_NE(page.html.find("MIT"), std::string::npos);
  EXPECT_NE(page.html.find("<script id=\"dteach-data\" type=\"application/json\">{"),
            std::string::npos);
  EXPECT_EQ(page.html.find("http://"), std::string::npos) << "a page must not load anything";
  EXPECT_EQ(page.html.find("src=\""), std::string::npos);
}

TEST_F(PageTest, SessionDirectoriesAreRecognizedByTheirFiles) {
  const fs::path d = dir_ / "session";
  fs::create_directories(d);
  fs::copy_file(file_, d / "log.h5");
  std::ofstream(d / "trajectory.h5") << "not a log";
  std::ofstream(d / "timeline.csv") << "t,from,to,trigger,event,behavior\n"
                                    << "1.5,locked,force_free,double_tap,\"double tap, joint 1\",force free\n";
  Source s = classify(d);
  EXPECT_EQ(s.kind, SourceKind::teach);
  ASSERT_EQ(s.logs.size(), 1U);  // trajectory.h5 is not read as a log
  EXPECT_EQ(s.logs[0].file, d / "log.h5");
  std::ofstream(d / "stats.json") << "{\"collisions\": [{\"t\": 2.0, \"peak_force\": 10}]}";
  s = classify(d);
  EXPECT_EQ(s.kind, SourceKind::replay);
  const auto j = nlohmann::json::parse(page_data({s}, Options{}));
  EXPECT_EQ(j["sources"][0]["kind"], "replay");
  EXPECT_EQ(j["sources"][0]["timeline"]["rows"][0][4], "double tap, joint 1");
  EXPECT_EQ(j["sources"][0]["stats"]["collisions"][0]["peak_force"], 10);
  fs::rename(d / "log.h5", d / "decided.h5");
  EXPECT_EQ(classify(d).kind, SourceKind::audit);
  fs::remove(d / "timeline.csv");
  EXPECT_EQ(classify(dir_).kind, SourceKind::logs);  // page.h5 and the session dir: logs
  EXPECT_THROW(static_cast<void>(classify(dir_ / "missing")), InputError);
  std::ofstream(d / "timeline.csv") << "t,from\n1,locked,extra\n";
  fs::rename(d / "decided.h5", d / "log.h5");
  try {
    static_cast<void>(page_data({classify(d)}, Options{}));
    ADD_FAILURE() << "a bad timeline row was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("timeline.csv' row 2: 3 cells, expected 2"),
              std::string::npos)
        << e.what();
  }
  // A byte that is not UTF-8 (Latin-1 "caf\xe9") ended the run as an internal error (exit 3).
  std::ofstream(d / "timeline.csv") << "t,from\n1,caf\xe9\n";
  try {
    static_cast<void>(page_data({classify(d)}, Options{}));
    ADD_FAILURE() << "a timeline that is not UTF-8 was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("timeline.csv': not UTF-8 text"), std::string::npos)
        << e.what();
  }
}

/// The full-resolution rows of every window of a page's log `L`: times and the 11 columns.
void window_rows(const nlohmann::json& L, std::vector<double>& t,
                 std::vector<std::vector<double>>& y) {
  const auto& sig = L["sig"];
  const double tick = std::pow(10.0, -sig["t_decimals"].get<int>());
  y.assign(sig["y"].size(), {});
  for (const auto& w : sig["windows"]) {
    const auto n = w["n"].get<std::size_t>();
    const auto bytes = unpack_bytes(w["z"].get<std::string>());
    std::size_t pos = 0;
    for (double x : read_column(bytes, pos, n, tick)) t.push_back(sig["t0"].get<double>() + x);
    for (std::size_t k = 0; k < y.size(); ++k) {
      const auto col = read_column(bytes, pos, n, std::pow(10.0, -sig["y_decimals"][k].get<int>()));
      y[k].insert(y[k].end(), col.begin(), col.end());
    }
  }
}

TEST_F(PageTest, EachCandidateNamesTheSetThatDecidedIt) {
  // Per-state sets: the candidates begun in force_free (the example's 8 s and 12 s taps) are
  // decided by the force-free set, and the page draws their (t1, t2) window with its t1 and t2:
  // it drew every window with the locked set's.
  Options o;
  recognizer::Params free = o.params;
  free.t1 = 0.05;
  free.t2 = 0.5;
  o.force_free = free;
  const auto j = nlohmann::json::parse(page_data({classify(file_)}, o));
  const auto& L = j["logs"][0];
  EXPECT_EQ(L["params"]["t2"], 0.3);
  EXPECT_EQ(L["params_force_free"]["t2"], 0.5);
  ASSERT_EQ(L["events"].size(), 3U);
  EXPECT_FALSE(L["events"][0].contains("set"));  // 1 s: locked
  EXPECT_EQ(L["events"][1]["set"], "force_free");
  EXPECT_EQ(L["events"][2]["set"], "force_free");
  // One set: neither field.
  const auto one = nlohmann::json::parse(page_data({classify(file_)}, Options{}));
  EXPECT_FALSE(one["logs"][0].contains("params_force_free"));
  EXPECT_FALSE(one["logs"][0]["events"][1].contains("set"));
}

/// `n` rows at 100 Hz of `dof` joints, every channel 0 (tau_ext the one recorded besides q, dq).
log::JointLog flat_log(const std::string& name, int dof, log::Index n) {
  log::JointLog g;
  g.meta.name = name;
  g.meta.dof = dof;
  g.meta.nominal_rate_hz = 100.0;
  g.layout.dof = dof;
  g.layout.set_channel(Channel::tau_ext, true);
  g.samples.resize(g.layout, n);
  for (log::Index i = 0; i < n; ++i) {
    g.samples.t[i] = 0.01 * static_cast<double>(i);
    for (Channel c : {Channel::q, Channel::dq, Channel::tau_ext}) g.samples[c].row(i).setZero();
  }
  return g;
}

TEST_F(PageTest, PlottedIntegralsAreTheOnesTheCandidatesReport) {
  // 100 Hz, a constant 2 Nm on joint 1 (each 10 ms interval adds 0.02 Nm s, ~10 in the 0.1 s
  // window: one interval more or less is 10 plotted steps of 0.001), a 20 Nm single tap every 2 s,
  // and one Inf sample at 5.005 s. The window at the sample before a candidate's start is what the
  // candidate reports as int_f: the page dropped an interval where t - s fell on a sample time
  // (no slack), and after the Inf its integral was NaN to the end of the log.
  log::JointLog g = flat_log("flat", 7, 3001);
  for (log::Index i = 0; i < g.samples.t.size(); ++i) {
    const double ph = std::fmod(g.samples.t[i], 2.0);
    g.samples[Channel::tau_ext](i, 0) =
        2.0 +
        ((ph > 1.0 && ph < 1.035) ? 20.0 * std::sin(std::numbers::pi * (ph - 1.0) / 0.035) : 0);
  }
  g.samples[Channel::tau_ext](500, 3) = std::numeric_limits<double>::infinity();
  const fs::path file = dir_ / "flat.h5";
  log::write_hdf5(file, std::span<const log::JointLog>(&g, 1));
  Options o;
  o.read.allow_nan = true;
  const auto j = nlohmann::json::parse(page_data({classify(file)}, o));
  const auto& L = j["logs"][0];
  std::vector<double> t;
  std::vector<std::vector<double>> y;
  window_rows(L, t, y);
  const double step = std::pow(10.0, -L["sig"]["y_decimals"][3].get<int>());
  ASSERT_LE(step, 0.001);
  ASSERT_GE(L["events"].size(), 14U);
  for (const auto& e : L["events"]) {
    const double t_start = e["t_start"].get<double>();
    // The last row before t_start.
    std::size_t at = t.size();
    for (std::size_t i = 0; i < t.size(); ++i) {
      if (t[i] < t_start - 1e-6) at = i;
    }
    ASSERT_LT(at, t.size()) << "no row before the candidate at " << t_start;
    EXPECT_NEAR(y[3][at], e["int_f"].get<double>(), step) << "candidate at " << t_start;
  }
}

TEST_F(PageTest, HugeAndTinyValuesKeepTheirDigits) {
  // The plotted integers are v 10^d with d from the panel's largest value: d was clamped to
  // [-6, 9], so 1e300 overflowed llround (drawn as -9.2e24) and 1e-12 became 0.
  for (const double x : {1e300, -2e25, 1e-12}) {
    log::JointLog g = flat_log("scale", 2, 201);
    g.samples[Channel::tau_ext](100, 1) = x;
    const fs::path file = dir_ / "scale.h5";
    log::write_hdf5(file, std::span<const log::JointLog>(&g, 1));
    Options o;
    o.params.c1 = {1e308, 1e308};  // no candidate: the envelope alone
    const auto j = nlohmann::json::parse(page_data({classify(file)}, o));
    const auto& sig = j["logs"][0]["sig"];
    // Column 5 is tau_ext2 (||dq||, its integral, ||tau_ext||, its integral, tau_ext1, tau_ext2).
    const int d = sig["y_decimals"][5].get<int>();
    double q = 0, peak = 0;
    for (const auto& v : sig["y"][5]) {
      q += v.get<double>();
      const double value = q * std::pow(10.0, -d);
      if (std::abs(value) > std::abs(peak)) peak = value;
    }
    EXPECT_NEAR(peak / x, 1.0, 1e-3) << x << " drawn as " << peak;
  }
}

TEST(Options, AreValidated) {
  Options o;
  o.columns = 3;
  EXPECT_THROW(o.validate(), ConfigError);
  o = Options{};
  o.full_resolution_s = -1;
  EXPECT_THROW(o.validate(), ConfigError);
}

}  // namespace
}  // namespace dteach::report
