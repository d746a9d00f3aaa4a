// Simulated dataset throughput (`dteach synth dataset`): one randomized 20 s scenario of the
// default options (draw + closed-loop simulation + labels, no file), per iteration, rotating
// through scenario indices so every event kind is in the mix. Target: 1000 such scenarios in
// under a minute on 2 cores, i.e. <= 120 ms of CPU per scenario. Run with
// --benchmark_repetitions=5 --benchmark_report_aggregates_only=true for the median.
#include <benchmark/benchmark.h>

#include "dteach/sim/dataset.hpp"

namespace {

namespace sim = dteach::sim;

void BM_DatasetScenario(benchmark::State& state) {
  static const dteach::model::RobotModel panda = dteach::model::RobotModel::panda();
  sim::DatasetOptions o;
  o.seed = 1;
  o.duration_s = 20.0;
  int index = 0;
  long long steps = 0;
  for (auto _ : state) {
    const sim::Scenario s = sim::draw_scenario(o, index++ % 64, &panda);
    const sim::ScenarioSummary r = sim::Simulate(s, &panda);
    steps += r.steps;
    benchmark::DoNotOptimize(r.log.samples.t.data());
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["steps_per_s"] =
      benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DatasetScenario)->Unit(benchmark::kMillisecond)->Iterations(64);

}  // namespace
