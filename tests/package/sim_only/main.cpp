// The installed simulator: a scripted closed-loop scenario on the built-in Panda (one double tap
// on link 5 at t = 1 s) and a seeded signal-level log. Exit 0 only if the scenario runs stably
// into a 3 s log at 100 Hz (301 samples) with its one double_tap label, and the same seed gives
// the same signal log twice.
#include <dteach/sim/scenario.hpp>
#include <dteach/sim/signals.hpp>

#include <cstdio>

int main() {
  const char* yaml = R"(name: consumer
seed: 1
duration_s: 3
initial_q: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
timeline:
  - {at: 0.0, mode: position}
  - at: 1.0
    double_tap: {link: panda_link5, point: [0, 0, 0.1], direction: [1, 0, 1], duration_s: 0.04, peak_n: 40, interval_s: 0.2, second_ratio: 1.0}
)";
  const dteach::sim::ScenarioSummary run =
      dteach::sim::Simulate(dteach::sim::parse_scenario(yaml, "consumer"));
  if (!run.ok() || run.log.size() != 301 || run.log.labels.size() != 1) {
    std::fprintf(stderr, "scenario: %s, %lld samples, %zu labels\n", run.message.c_str(),
                 static_cast<long long>(run.log.size()), run.log.labels.size());
    return 1;
  }
  dteach::sim::SignalOptions o;
  o.seed = 7;
  o.duration_s = 60.0;
  const dteach::sim::SignalSummary a = dteach::sim::GenerateSignals(o);
  const dteach::sim::SignalSummary b = dteach::sim::GenerateSignals(o);
  if (!a.ok() || a.logs.at(0).labels.empty() || a.logs.at(0).labels != b.logs.at(0).labels) {
    std::fprintf(stderr, "signals: %s\n", a.message.c_str());
    return 1;
  }
  return 0;
}
