// Per-state tuning (tune_states.hpp): the cut of the logs by state, checked on a hand-built log,
// and `--per-state` end to end (TuneStates + its calibration file) on the shipped CI dataset.
#include "dteach/tuning/tune_states.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "dteach/core/error.hpp"
#include "dteach/core/yaml.hpp"
#include "dteach/recognizer/param_sets.hpp"
#include "dteach/recognizer/params_io.hpp"

namespace dteach::tuning {
namespace {

using log::BehaviorState;
using log::Channel;

/// 100 Hz, 2 joints, 601 rows: locked rows 0-199, force-free 200-499, locked 500-600; a 5 Nm
/// sample at rows 99 and 205 (a tap), labels starting at 0.99 s, 2.05 s and 5.5 s.
log::JointLog hand_log() {
  log::JointLog lg;
  lg.meta.name = "h";
  lg.meta.dof = 2;
  lg.layout.dof = 2;
  lg.layout.set_channel(Channel::tau_ext, true);
  lg.layout.has_state = true;
  lg.samples.resize(lg.layout, 601);
  for (log::Index i = 0; i < 601; ++i) {
    lg.samples.t[i] = 0.01 * static_cast<double>(i);
    for (Channel c : {Channel::q, Channel::dq, Channel::tau_ext}) lg.samples[c].row(i).setZero();
    const bool free = i >= 200 && i < 500;
    lg.samples.state[i] =
        static_cast<int>(free ? BehaviorState::force_free : BehaviorState::locked);
  }
  lg.samples[Channel::tau_ext](99, 0) = 5.0;
  lg.samples[Channel::tau_ext](205, 0) = 5.0;
  auto label = [](double t0) {
    log::Label l;
    l.kind = log::LabelKind::double_tap;
    l.t_start = t0;
    l.t_end = t0 + 0.2;
    return l;
  };
  lg.labels = {label(0.99), label(2.05), label(5.5)};
  return lg;
}

TEST(TuneStates, PiecesAreTheRunsOfAStateAfterAQuietSpell) {
  std::vector<log::JointLog> logs{hand_log()};
  const TuneData data = make_data(std::move(logs));
  recognizer::Params prior;
  prior.c1 = {2, 2};  // quiet: every |tau_ext_i| < 2 / 4 = 0.5 Nm, for s = 0.1 s
  const TuneData locked = state_data(data, TuneState::locked, prior, 4.0);
  ASSERT_EQ(locked.logs.size(), 2u);
  // The log's first run starts at its first row (no history to wait for) and ends one row after
  // the state's last (row 200, where a double tap leaving LOCKED is decided).
  EXPECT_EQ(locked.logs[0].name, "h@locked1");
  EXPECT_EQ(locked.logs[0].log.size(), 201);
  EXPECT_DOUBLE_EQ(locked.logs[0].log.t()[0], 0.0);
  ASSERT_EQ(locked.logs[0].log.labels.size(), 1u);
  EXPECT_DOUBLE_EQ(locked.logs[0].log.labels[0].t_start, 0.99);
  // The second locked run starts at row 500, quiet from there: 0.1 s later, row 510, to row 600.
  EXPECT_EQ(locked.logs[1].name, "h@locked2");
  EXPECT_NEAR(locked.logs[1].log.t()[0], 5.10, 1e-9);
  EXPECT_EQ(locked.logs[1].log.size(), 91);
  EXPECT_EQ(locked.logs[1].log.labels.size(), 1u);  // 5.5 s
  // Force-free rows 200-499: the 5 Nm sample at row 205 breaks the quiet spell that began at
  // 200, so the piece starts at row 216 (quiet since 206, 0.1 s later) and ends at row 500. The
  // label at 2.05 s lies before its start and is lost (docs/formats.md, per-state tuning).
  const TuneData free = state_data(data, TuneState::force_free, prior, 4.0);
  ASSERT_EQ(free.logs.size(), 1u);
  EXPECT_EQ(free.logs[0].name, "h@force_free1");
  EXPECT_NEAR(free.logs[0].log.t()[0], 2.16, 1e-9);
  EXPECT_NEAR(free.logs[0].log.t()[free.logs[0].log.size() - 1], 5.00, 1e-9);
  EXPECT_TRUE(free.logs[0].log.labels.empty());
  // Its timeline: force-free throughout, the last row (the state left) locked.
  EXPECT_EQ(*free.logs[0].timeline.at(4.99), BehaviorState::force_free);
  EXPECT_EQ(*free.logs[0].timeline.at(5.00), BehaviorState::locked);
}

TEST(TuneStates, ALogWithoutStateIsWhollyLocked) {
  log::JointLog lg = hand_log();
  lg.layout.has_state = false;
  lg.samples.state.resize(0);
  std::vector<log::JointLog> logs{lg};
  const TuneData data = make_data(std::move(logs));
  recognizer::Params prior;
  prior.c1 = {2, 2};
  EXPECT_EQ(state_data(data, TuneState::force_free, prior, 4.0).logs.size(), 0u);
  const TuneData locked = state_data(data, TuneState::locked, prior, 4.0);
  ASSERT_EQ(locked.logs.size(), 1u);
  EXPECT_EQ(locked.logs[0].log.size(), 601);
  EXPECT_EQ(locked.logs[0].log.labels.size(), 3u);
}

TEST(TuneStates, AStateWithoutDataIsANamedError) {
  log::JointLog lg = hand_log();
  std::vector<log::JointLog> logs{lg, lg};
  const TuneData data = make_data(std::move(logs));
  recognizer::ParamSets priors;
  priors.locked.c1 = priors.force_free.c1 = {2, 2};
  TuneOptions o;
  o.starts = 1;
  o.temperatures = {0.1};
  o.threads = 1;
  try {
    (void)TuneStates(o, priors, data);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    // Locked has pieces with labels; force-free has two pieces and no double-tap label left.
    EXPECT_NE(std::string(e.what()).find("tune --per-state: force_free state (2 pieces"),
              std::string::npos)
        << e.what();
  }
}

TEST(TuneStates, PerStateEndToEndOnTheCiDataset) {
  // 8 of the shipped simulated logs (locked <-> force-free by double tap, both states labelled),
  // a short schedule: seconds, not minutes.
  const std::filesystem::path paths[] = {std::string(DTEACH_SOURCE_DIR) + "/datasets/ci/sim.h5"};
  TuneData data = load_data(paths);
  data.logs.resize(8);
  recognizer::ParamSets priors;  // Table 2 for both
  priors.force_free.e_f = 1.0;   // a different force-free prior: each state must start from its own
  TuneOptions o;
  o.starts = 1;
  o.temperatures = {0.1, 0.01};
  o.max_iterations = 20;
  o.threads = 1;
  o.seed = 1;
  std::vector<std::pair<std::int64_t, std::int64_t>> ticks;
  const StatesSummary s = TuneStates(o, priors, data, [&](std::int64_t done, std::int64_t total) {
    ticks.emplace_back(done, total);
  });
  // One job (progress.hpp): from 0 to its end, done never back nor past total. Planned at the
  // first tick: 1 start x 2 temperatures for each set; at the last, one solve per stage.
  ASSERT_FALSE(ticks.empty());
  EXPECT_EQ(ticks.front(), std::make_pair(std::int64_t{0}, std::int64_t{4}));
  for (std::size_t k = 0; k < ticks.size(); ++k) {
    EXPECT_LE(ticks[k].first, ticks[k].second) << "tick " << k;
    if (k > 0) {
      EXPECT_GE(ticks[k].first, ticks[k - 1].first) << "tick " << k;
    }
  }
  const auto solves =
      static_cast<std::int64_t>(s.locked.stages.size() + s.force_free.stages.size());
  EXPECT_EQ(ticks.back(), std::make_pair(solves, solves));
  EXPECT_EQ(s.locked.options.prior, priors.locked);
  EXPECT_EQ(s.force_free.options.prior, priors.force_free);
  // Each state was tuned on its own pieces only.
  for (const std::string& name : s.locked.train_logs) {
    EXPECT_NE(name.find("@locked"), std::string::npos) << name;
  }
  for (const std::string& name : s.force_free.train_logs) {
    EXPECT_NE(name.find("@force_free"), std::string::npos) << name;
  }
  const TuneData free = state_data(data, TuneState::force_free, priors.force_free, o.c1_factor);
  ASSERT_GE(free.logs.size(), 2u);
  for (const TuneData::Entry& e : free.logs) {
    const auto& st = e.log.samples.state;
    for (log::Index i = 0; i + 1 < st.size(); ++i) {
      ASSERT_EQ(st[i], static_cast<int>(BehaviorState::force_free)) << e.name << " row " << i;
    }
  }
  // The tuner keeps the prior unless it is beaten exactly on training (tune.hpp): per state.
  EXPECT_FALSE(better(s.locked.prior_train, s.locked.tuned_train));
  EXPECT_FALSE(better(s.force_free.prior_train, s.force_free.tuned_train));
  // The file holds both sets: the base map is the locked one, the section the force-free one.
  const std::string y = calibration_yaml(s, data, {"dteach tune x --per-state", ""});
  EXPECT_EQ(recognizer::parse_param_sets(y, "tuned"), s.tuned());
  EXPECT_EQ(recognizer::parse_params(y, "tuned"), s.locked.tuned);
  EXPECT_NE(y.find("\ntuning:\n  schema: dteach.tune/1\n"), std::string::npos);
  EXPECT_NE(y.find("\ntuning_force_free:\n  schema: dteach.tune/1\n"), std::string::npos);
  // Each section's data: is the input file with its hash (the pieces keep the input's files).
  ASSERT_EQ(data.files.size(), 1U);
  const std::string file_line = "\n    - {file: " + yaml::quoted(data.files[0].first) +
                                ", sha256: " + data.files[0].second + "}\n";
  const std::size_t first = y.find(file_line);
  ASSERT_NE(first, std::string::npos) << y;
  const std::size_t second = y.find(file_line, first + 1);
  ASSERT_NE(second, std::string::npos) << y;
  const std::size_t free_section = y.find("\ntuning_force_free:\n");
  EXPECT_LT(first, free_section);
  EXPECT_GT(second, free_section);
  // Each section is the one-set file's, from the pieces its set was tuned on (of which only the
  // files are written): the log need not be cut again to write it.
  const TuneData locked = state_data(data, TuneState::locked, priors.locked, o.c1_factor);
  const auto section = [&](const TuneSummary& set, const TuneData& pieces) {
    const std::string one = calibration_yaml(set, pieces, {"dteach tune x --per-state", ""});
    return one.substr(one.find("\ntuning:\n") + std::string("\ntuning:\n").size());
  };
  EXPECT_EQ(y.substr(y.find("\ntuning:\n")),
            "\ntuning:\n" + section(s.locked, locked) + "tuning_force_free:\n" +
                section(s.force_free, free));
}

}  // namespace
}  // namespace dteach::tuning
