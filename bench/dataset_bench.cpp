// Simulated dataset throughput (`dteach synth dataset`): one randomized 20 s scenario of the
// default options (draw + closed-loop simulation + labels, no file), per iteration, rotating
// through scenario indices so every event kind is in the mix. Target: 1000 such scenarios in
// under a minute on 2 cores, i.e. <= 120 ms of CPU per scenario. Run with
// --benchmark_repetitions=5 --benchmark_report_aggregates_only=true for the median.
// Limit: the idle-core scaling: BM_DatasetFile/threads:2 at best half of threads:1's wall time
//   (target <= 1/1.6).
//
// BM_DatasetFile/threads:N: GenerateDataset of 8 such scenarios into an HDF5 file (default
// compression) with N workers, wall time: the workers simulate and compress, the calling thread
// only stores chunks, so 2 threads should take <= 1/1.6 of 1 thread's time on 2 idle cores.
#include <benchmark/benchmark.h>

#include <unistd.h>

#include <filesystem>
#include <string>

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

void BM_DatasetFile(benchmark::State& state) {
  namespace fs = std::filesystem;
  static const dteach::model::RobotModel panda = dteach::model::RobotModel::panda();
  sim::DatasetOptions o;
  o.seed = 1;
  o.count = 8;
  o.duration_s = 20.0;
  o.threads = static_cast<int>(state.range(0));
  const fs::path out =
      fs::temp_directory_path() / ("dteach-bench-dataset-" + std::to_string(::getpid()) + ".h5");
  for (auto _ : state) {
    const sim::DatasetSummary s = sim::GenerateDataset(o, out, {}, &panda);
    if (!s.ok()) state.SkipWithError("dataset not ok");
  }
  state.counters["file_MB"] = static_cast<double>(fs::file_size(out)) / 1e6;
  std::error_code ec;
  fs::remove(out, ec);
  state.SetItemsProcessed(state.iterations() * o.count);
}
BENCHMARK(BM_DatasetFile)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(2);

}  // namespace
