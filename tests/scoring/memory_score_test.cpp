// scoring::score over logs in memory (the Python module's dteach.score on Log objects): the
// summary of score() over the files the logs were read from, for any thread count; progress,
// keep_going and the first error in log order as score() over paths has them.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "dteach/core/error.hpp"
#include "dteach/log/log.hpp"
#include "dteach/scoring/scoring.hpp"

namespace {

namespace fs = std::filesystem;
using dteach::scoring::MemoryLog;
using dteach::scoring::ScoreOptions;

const fs::path kCi = fs::path(DTEACH_SOURCE_DIR) / "datasets" / "ci";

/// datasets/ci's logs, read, each with the file it came from.
const std::vector<std::pair<dteach::log::JointLog, std::string>>& ci_logs() {
  static const auto logs = [] {
    std::vector<std::pair<dteach::log::JointLog, std::string>> out;
    for (const auto& ref : dteach::log::list_logs(std::vector<fs::path>{kCi}))
      out.emplace_back(dteach::log::read_log(ref), ref.file.string());
    return out;
  }();
  return logs;
}

std::vector<MemoryLog> memory_of(
    const std::vector<std::pair<dteach::log::JointLog, std::string>>& logs) {
  std::vector<MemoryLog> out;
  for (const auto& [log, file] : logs) out.push_back({&log, file});
  return out;
}

TEST(MemoryScore, EqualsScoreOfTheFilesForAnyThreadCount) {
  const auto& logs = ci_logs();
  ASSERT_GT(logs.size(), 3u);
  const dteach::recognizer::Params params;
  ScoreOptions o;
  const std::vector<fs::path> paths{kCi};
  const std::string from_files = dteach::scoring::score(paths, params, o).to_json();
  const std::vector<MemoryLog> memory = memory_of(logs);
  const std::thread::id caller = std::this_thread::get_id();
  for (const int threads : {1, 2, 3, 7}) {
    o.threads = threads;
    std::vector<std::pair<std::int64_t, std::int64_t>> ticks;
    bool elsewhere = false;
    const auto s =
        dteach::scoring::score(memory, params, o, [&](std::int64_t done, std::int64_t total) {
          ticks.emplace_back(done, total);
          elsewhere |= std::this_thread::get_id() != caller;
        });
    EXPECT_FALSE(elsewhere) << threads << " threads: a tick came from a worker";
    // The options are recorded in the summary; the thread count is not in the JSON.
    EXPECT_EQ(s.to_json(), from_files) << threads << " threads";
    ASSERT_EQ(s.logs.size(), logs.size());
    EXPECT_EQ(s.logs.front().file, logs.front().second);
    // (0, n), (1, n), ..., (n, n) on this thread, in order.
    ASSERT_EQ(ticks.size(), logs.size() + 1) << threads << " threads";
    for (std::size_t k = 0; k < ticks.size(); ++k) {
      EXPECT_EQ(ticks[k].first, static_cast<std::int64_t>(k));
      EXPECT_EQ(ticks[k].second, static_cast<std::int64_t>(logs.size()));
    }
  }
}

/// A log without tau_ext, which score_log refuses with an InputError.
dteach::log::JointLog without_tau(dteach::log::JointLog log) {
  log.layout.set_channel(dteach::log::Channel::tau_ext, false);
  log.layout.set_channel(dteach::log::Channel::tau_J, true);
  log.samples[dteach::log::Channel::tau_J] = log.samples[dteach::log::Channel::tau_ext];
  log.samples[dteach::log::Channel::tau_ext].resize(
      0, log.samples[dteach::log::Channel::tau_J].cols());
  return log;
}

TEST(MemoryScore, KeepGoingSkipsALogThatFailsAndTheFirstFailureEndsTheRunOtherwise) {
  const auto& logs = ci_logs();
  const dteach::log::JointLog bad1 = without_tau(logs[1].first);
  const dteach::log::JointLog bad3 = without_tau(logs[3].first);
  std::vector<MemoryLog> memory = memory_of(logs);
  memory[1] = {&bad1, "bad1.h5"};
  memory[3] = {&bad3, "bad3.h5"};
  const dteach::recognizer::Params params;
  for (const int threads : {1, 2}) {
    ScoreOptions o;
    o.threads = threads;
    // Without keep_going: the first bad log in log order, whatever the threads finish first.
    try {
      (void)dteach::scoring::score(memory, params, o);
      ADD_FAILURE() << "a log without tau_ext was scored";
    } catch (const dteach::InputError& e) {
      EXPECT_NE(std::string(e.what()).find("bad1.h5"), std::string::npos) << e.what();
    }
    o.keep_going = true;
    std::int64_t last_done = -1;
    const auto s = dteach::scoring::score(
        memory, params, o, [&](std::int64_t done, std::int64_t) { last_done = done; });
    ASSERT_EQ(s.skipped.size(), 2u);
    EXPECT_NE(s.skipped[0].find("bad1.h5"), std::string::npos) << s.skipped[0];
    EXPECT_NE(s.skipped[1].find("bad3.h5"), std::string::npos) << s.skipped[1];
    ASSERT_EQ(s.logs.size(), logs.size() - 2);
    EXPECT_EQ(s.logs[1].file, logs[2].second);
    EXPECT_EQ(last_done, static_cast<std::int64_t>(logs.size()));
    // The rest is scored as if the bad logs were not there.
    std::vector<MemoryLog> good = memory_of(logs);
    good.erase(good.begin() + 3);
    good.erase(good.begin() + 1);
    ScoreOptions plain;
    plain.keep_going = true;
    EXPECT_EQ(s.total.tp, dteach::scoring::score(good, params, plain).total.tp);
    // Nothing left to score is an error, not an empty summary.
    const std::vector<MemoryLog> none = {{&bad1, "bad1.h5"}, {&bad3, "bad3.h5"}};
    EXPECT_THROW((void)dteach::scoring::score(none, params, o), dteach::InputError);
  }
}

/// No log is no score (empty totals read as F1 1), for logs in memory and for paths alike.
TEST(MemoryScore, NothingToScoreIsAnInputError) {
  ScoreOptions o;
  for (const bool keep_going : {false, true}) {
    o.keep_going = keep_going;
    const dteach::recognizer::Params params;
    EXPECT_THROW((void)dteach::scoring::score(std::span<const MemoryLog>{}, params, o),
                 dteach::InputError);
    EXPECT_THROW((void)dteach::scoring::score(std::span<const fs::path>{}, params, o),
                 dteach::InputError);
  }
}

TEST(MemoryScore, NullLogIsAConfigError) {
  const std::vector<MemoryLog> memory = {{nullptr, "x.h5"}};
  EXPECT_THROW((void)dteach::scoring::score(memory, dteach::recognizer::Params{}, ScoreOptions{}),
               dteach::ConfigError);
}

}  // namespace
