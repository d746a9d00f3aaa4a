// Randomized simulated datasets (libs/sim dataset.hpp): options, determinism across thread
// counts, the labels drawn, the streamed file, and what the paper's recognizer makes of them.
#include "dteach/sim/dataset.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "dteach/core/error.hpp"
#include "dteach/log/io.hpp"
#include "dteach/recognizer/recognizer.hpp"
#include "dteach/scoring/recognize.hpp"

namespace dteach::sim {
namespace {

namespace fs = std::filesystem;

std::string config_error(const DatasetOptions& o) {
  try {
    o.validate();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "<valid>";
}

TEST(DatasetOptions, DefaultsAreValidAndBadOptionsNameTheField) {
  EXPECT_EQ(config_error(DatasetOptions{}), "<valid>");
  DatasetOptions o;
  o.count = 0;
  EXPECT_EQ(config_error(o), "dataset option count = 0: must be in 1..1000000");
  o = {};
  o.threads = 0;
  EXPECT_EQ(config_error(o), "dataset option threads = 0: must be in 1..256");
  o = {};
  o.duration_s = 2.0;
  EXPECT_EQ(config_error(o), "dataset option duration_s = 2: must be in [5, 3600] s");
  o = {};
  o.interval.range = {0.3, 0.1};
  EXPECT_NE(
      config_error(o).find("dataset option interval.range = [0.3, 0.1]: must be a range lo <= hi"),
      std::string::npos)
      << config_error(o);
  o = {};
  o.interval.range = {0.05, 0.3};  // taps of up to 60 ms would overlap
  EXPECT_NE(config_error(o).find("the taps must not overlap"), std::string::npos)
      << config_error(o);
  o = {};
  o.second_ratio = {0.0, 0.0};  // a single tap, labelled a double tap
  EXPECT_EQ(config_error(o), "dataset option second_ratio = [0, 0]: must be > 0");
  o = {};
  o.locked.push = -1.0;
  EXPECT_EQ(config_error(o), "dataset option locked.push = -1: must be a finite number >= 0");
  o = {};
  o.p_static_estimator = 0.7;
  o.p_mismatched_observer = 0.5;
  EXPECT_NE(config_error(o).find("p_static_estimator + p_mismatched_observer = 1.2"),
            std::string::npos);
  o = {};
  o.log_hz = 300.0;
  EXPECT_NE(config_error(o).find("log_hz = 300"), std::string::npos);
  o = {};
  o.name = "a/b";
  EXPECT_NE(config_error(o).find("dataset option name = 'a/b'"), std::string::npos);
}

TEST(Dataset, DrawnScenariosRespectTheDistributions) {
  // 200 drawn scenarios (no simulation): every initial pose inside the joint limits minus the
  // margin, every tap duration, interval and second ratio inside its configured range, events
  // inside the scenario, and scenario i independent of the options' count.
  DatasetOptions o;
  o.seed = 3;
  o.interval.range = {0.12, 0.25};
  const model::RobotModel panda = model::RobotModel::panda();
  int double_taps = 0;
  for (int i = 0; i < 200; ++i) {
    const Scenario s = draw_scenario(o, i, &panda);
    ASSERT_NO_THROW(s.validate(panda)) << s.name;
    for (int j = 0; j < 7; ++j) {
      const auto& c = panda.calibration().joints[static_cast<std::size_t>(j)];
      const double m = o.pose_margin * (c.q_max - c.q_min);
      EXPECT_GE(s.initial_q[static_cast<std::size_t>(j)], c.q_min + m);
      EXPECT_LE(s.initial_q[static_cast<std::size_t>(j)], c.q_max - m);
    }
    for (const Entry& e : s.timeline) {
      EXPECT_LT(e.at.lo, o.duration_s);
      if (e.kind != EntryKind::tap && e.kind != EntryKind::double_tap) continue;
      EXPECT_GE(e.tap_s.lo, o.tap_s.lo);
      EXPECT_LE(e.tap_s.lo, o.tap_s.hi);
      if (e.kind == EntryKind::double_tap) {
        ++double_taps;
        EXPECT_GE(e.interval_s.lo, 0.12);
        EXPECT_LE(e.interval_s.lo, 0.25);
        EXPECT_GE(e.second_ratio.lo, o.second_ratio.lo);
        EXPECT_LE(e.second_ratio.lo, o.second_ratio.hi);
      }
    }
  }
  EXPECT_GT(double_taps, 300);  // ~2-3 per 20 s scenario
  DatasetOptions more = o;
  more.count = 7;
  more.threads = 3;
  const Scenario a = draw_scenario(o, 5, &panda), b = draw_scenario(more, 5, &panda);
  ASSERT_EQ(a.timeline.size(), b.timeline.size());
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.initial_q, b.initial_q);
}

TEST(Dataset, SameSeedGivesIdenticalLogsForAnyThreadCount) {
  DatasetOptions o;
  o.count = 5;
  o.seed = 11;
  o.duration_s = 8.0;
  std::vector<std::vector<log::JointLog>> runs(3);
  for (int threads = 1; threads <= 3; ++threads) {
    o.threads = threads;
    const DatasetSummary s = sim::GenerateDataset(o, runs[static_cast<std::size_t>(threads - 1)]);
    ASSERT_TRUE(s.ok()) << s.message;
    EXPECT_EQ(s.entries.size(), 5u);
  }
  for (int r = 1; r < 3; ++r) {
    ASSERT_EQ(runs[0].size(), runs[static_cast<std::size_t>(r)].size());
    for (std::size_t i = 0; i < runs[0].size(); ++i) {
      const log::JointLog& a = runs[0][i];
      const log::JointLog& b = runs[static_cast<std::size_t>(r)][i];
      EXPECT_EQ(a.meta, b.meta);
      EXPECT_EQ(a.labels, b.labels);
      ASSERT_EQ(a.size(), b.size());
      // Bit-exact: equality of doubles, not a tolerance.
      EXPECT_TRUE((a.samples.t.array() == b.samples.t.array()).all());
      EXPECT_TRUE((a.samples.state.array() == b.samples.state.array()).all());
      for (log::Channel c : log::kAllChannels) {
        if (!a.layout.has_channel(c)) continue;
        EXPECT_TRUE((a.samples[c].array() == b.samples[c].array()).all())
            << log::channel_name(c) << " of log " << i;
      }
    }
  }
  // Another seed differs.
  o.seed = 12;
  o.count = 1;
  std::vector<log::JointLog> other;
  ASSERT_TRUE(sim::GenerateDataset(o, other).ok());
  EXPECT_FALSE((other[0].tau_J().array() == runs[0][0].tau_J().array()).all());
}

/// Scores the logs with Table 2 and a = 0.8: recognized events against double-tap labels.
struct Sanity {
  int locked_double_taps = 0, locked_recognized = 0;
  int push_labels = 0, recognized_in_push = 0;
  int recognized_outside_double_taps = 0;
};

Sanity recognize_all(const std::vector<log::JointLog>& logs) {
  recognizer::Params p;
  p.a = 0.8;
  Sanity s;
  for (const log::JointLog& lg : logs) {
    const recognizer::Result r = scoring::recognize(lg, p);
    auto state_at = [&](double t) {
      const log::Index k =
          std::min<log::Index>(lg.size() - 1, static_cast<log::Index>(std::lround(t * 100.0)));
      return static_cast<log::BehaviorState>(lg.samples.state[k]);
    };
    for (const log::Label& l : lg.labels) {
      int hits = 0;
      for (const recognizer::Event& e : r.events) {
        if (e.recognized && e.t_p1 >= l.t_start - 0.02 && e.t_p1 <= l.t_end) ++hits;
      }
      if (l.kind == log::LabelKind::double_tap &&
          state_at(l.t_start) == log::BehaviorState::locked) {
        if (std::getenv("DTEACH_DEBUG") != nullptr) {
          std::printf("%s label %.2f..%.2f j%d:", lg.meta.name.c_str(), l.t_start, l.t_end,
                      l.joint);
          for (const recognizer::Event& e : r.events)
            if (e.t_p1 >= l.t_start - 0.05 && e.t_p1 <= l.t_end)
              std::printf(" [%s]", recognizer::describe(e).c_str());
          std::printf("\n");
        }
        ++s.locked_double_taps;
        if (hits > 0) ++s.locked_recognized;
      }
      if (l.kind == log::LabelKind::push) {
        ++s.push_labels;
        s.recognized_in_push += hits;
      }
    }
    for (const recognizer::Event& e : r.events) {
      if (!e.recognized) continue;
      bool inside = false;
      for (const log::Label& l : lg.labels) {
        if (l.kind == log::LabelKind::double_tap && e.t_p1 >= l.t_start - 0.02 && e.t_p1 <= l.t_end)
          inside = true;
      }
      if (!inside) ++s.recognized_outside_double_taps;
    }
  }
  return s;
}

TEST(Dataset, LabelsOfEveryKindAndTheRecognizerSeesTheDoubleTaps) {
  // 16 scenarios of 20 s, exact observer only (the estimator's realism is the next test's):
  // every event kind appears; with Table 2 and a = 0.8 most locked double taps (second tap
  // 85-110 % of the first) are recognized, and no push or squeeze is.
  DatasetOptions o;
  o.count = 16;
  o.seed = 5;
  o.threads = 2;
  o.p_static_estimator = 0.0;
  o.p_mismatched_observer = 0.0;
  std::vector<log::JointLog> logs;
  const DatasetSummary s = sim::GenerateDataset(o, logs);
  ASSERT_TRUE(s.ok()) << s.message;
  std::printf("%s", s.brief_report().c_str());
  using K = log::LabelKind;
  for (K k : {K::double_tap, K::single_tap, K::pseudo_double_tap, K::push, K::teaching, K::release,
              K::collision}) {
    EXPECT_GT(s.label_counts[static_cast<std::size_t>(k)], 0) << log::to_string(k);
  }
  long long labels = 0;
  for (const log::JointLog& lg : logs) {
    EXPECT_NO_THROW(log::validate(lg, {}, {})) << lg.meta.name;
    EXPECT_EQ(lg.meta.extra.at("synth_generator"), "dteach-sim-dataset");
    labels += static_cast<long long>(lg.labels.size());
    EXPECT_EQ(lg.size(), 2001);
  }
  long long counted = 0;
  for (long long c : s.label_counts) counted += c;
  EXPECT_EQ(labels, counted);
  const Sanity r = recognize_all(logs);
  std::printf(
      "locked double taps recognized %d/%d, recognitions inside %d push labels %d, "
      "outside double taps %d\n",
      r.locked_recognized, r.locked_double_taps, r.push_labels, r.recognized_in_push,
      r.recognized_outside_double_taps);
  ASSERT_GT(r.locked_double_taps, 10);
  EXPECT_GT(r.locked_recognized, 0.7 * r.locked_double_taps);
  EXPECT_GT(r.push_labels, 3);
  EXPECT_EQ(r.recognized_in_push, 0);
}

TEST(Dataset, StreamsIntoOneHdf5FileOnlyOnSuccess) {
  // The written file holds the same logs as the in-memory run, in index order; an unwritable
  // target leaves nothing behind.
  DatasetOptions o;
  o.count = 3;
  o.seed = 2;
  o.duration_s = 6.0;
  o.threads = 2;
  const fs::path dir = fs::temp_directory_path() / ("dteach_ds_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path file = dir / "ds.h5";
  int calls = 0;
  const DatasetSummary s = sim::GenerateDataset(o, file, [&](int done, int count) {
    ++calls;
    EXPECT_EQ(count, 3);
    EXPECT_EQ(done, calls);
  });
  ASSERT_TRUE(s.ok()) << s.message;
  EXPECT_EQ(calls, 3);
  std::vector<log::JointLog> mem;
  ASSERT_TRUE(sim::GenerateDataset(o, mem).ok());
  const std::vector<fs::path> paths{file};
  const std::vector<log::JointLog> back = log::read_logs(paths);
  ASSERT_EQ(back.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(back[i].meta.name, mem[i].meta.name);
    EXPECT_EQ(back[i].labels, mem[i].labels);
    EXPECT_TRUE((back[i].tau_ext().array() == mem[i].tau_ext().array()).all());
  }
  EXPECT_THROW((void)sim::GenerateDataset(o, dir / "missing" / "ds.h5"), Error);
  EXPECT_FALSE(fs::exists(dir / "missing"));
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir)) files += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(files, 1u);  // no temporary left
  fs::remove_all(dir);
}

}  // namespace
}  // namespace dteach::sim
