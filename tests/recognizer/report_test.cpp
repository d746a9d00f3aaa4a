#include "dteach/recognizer/report.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "dteach/recognizer/params_io.hpp"
#include "dteach/scoring/recognize.hpp"
#include "signal.hpp"

namespace dteach::recognizer {
namespace {

std::vector<LogEvents> sample_events() {
  test::Signal s = test::Signal::uniform(4.0, 0.01);
  s.tap(3, 1.00, 10.0);
  s.tap(3, 1.20, 10.0);
  s.tap(3, 3.00, 10.0);  // single tap -> timeout
  return {{"f.h5", "run1", scoring::recognize(s.to_log(), Params{})}};
}

TEST(Report, CsvHasOneRowPerEventWithEmptyCellsForAbsentNumbers) {
  const std::string csv = events_csv(sample_events());
  EXPECT_EQ(
      csv,
      "file,log,outcome,reason,joint,t_start,t_p1,p1,ratio,c2,t_p2,p2,t_v,t_decided,int_v,int_f\n"
      "f.h5,run1,recognized,recognized,4,0.99,1,10,2.5,9.9,1.2,10,0.19999999999999996,1.21,0,0\n"
      "f.h5,run1,rejected,timeout,4,2.99,3,10,2.5,9.9,,,,3.3000000000000003,0,0\n");
}

TEST(Report, JsonCarriesParamsAndEvents) {
  const auto j = nlohmann::json::parse(events_json(sample_events(), Params{}));
  EXPECT_EQ(j["params"]["c1"].size(), 7u);
  ASSERT_EQ(j["logs"].size(), 1u);
  const auto& ev = j["logs"][0]["events"];
  ASSERT_EQ(ev.size(), 2u);
  EXPECT_EQ(ev[0]["outcome"], "recognized");
  EXPECT_EQ(ev[0]["joint"], 4);
  EXPECT_EQ(ev[1]["reason"], "timeout");
  EXPECT_TRUE(ev[1]["p2"].is_null());
}

// The params object every report writes: the paper's parameters in the order written, numbers
// that round-trip bit for bit, the decay rule's three only when it is used.
TEST(Report, ParamsJsonKeepsOrderAndNumbers) {
  Params p;
  p.a = 0.1 + 0.2;  // 0.30000000000000004: needs all 17 digits
  p.c1 = {8, 8, 4, 4, 2, 2, 1.0 / 3.0};
  const auto j = nlohmann::ordered_json::parse(to_json(p));
  std::vector<std::string> keys;
  for (const auto& [k, v] : j.items()) keys.push_back(k);
  EXPECT_EQ(keys, (std::vector<std::string>{"c1", "a", "t1", "t2", "s", "e_v", "e_f", "dip"}));
  EXPECT_EQ(j["a"].get<double>(), 0.1 + 0.2);
  EXPECT_EQ(j["c1"][6].get<double>(), 1.0 / 3.0);
  EXPECT_EQ(j["e_v"].get<double>(), p.e_v);  // degrees, as in Params
  p.c2_mode = C2Mode::decay;
  const auto d = nlohmann::ordered_json::parse(to_json(p));
  EXPECT_EQ(d.size(), 11u);
  EXPECT_EQ(d["c2_mode"], "decay");
  EXPECT_EQ(d["a_min"].get<double>(), p.a_min);
  EXPECT_EQ(d["tau_r"].get<double>(), p.tau_r);
}

TEST(Report, TextCountsOutcomes) {
  const std::string text = events_text(sample_events());
  EXPECT_NE(text.find("recognized 1"), std::string::npos) << text;
  EXPECT_NE(text.find("timeout 1"), std::string::npos) << text;
  EXPECT_NE(text.find("candidates: 2"), std::string::npos) << text;
}

}  // namespace
}  // namespace dteach::recognizer
