// Recognizer tuning: cost of one exact evaluation (recognizer + scoring over the training split)
// against one whole tuning run, on six 60 s logs of the signal-level generator (seed 11); and
// `dteach tune datasets/ci --prior calibration/paper-dcra.yaml --seed 1` (the README's command)
// with every start through every temperature on one thread (the old schedule), with duplicate
// starts dropped on one thread, and dropped on all threads. Wall time is the figure (UseRealTime);
// `cpu_s` is the process CPU time of one run, all threads together.
// Limit: BM_TuneCi on all threads at best half of dedup:1 on one thread (2 cores); target <= 0.3x
//   of threads:1/dedup:0.
#include <benchmark/benchmark.h>

#include <ctime>
#include <filesystem>
#include <thread>

#include "dteach/recognizer/params_io.hpp"
#include "dteach/sim/signals.hpp"
#include "dteach/tuning/tune.hpp"

namespace {

using namespace dteach;

const tuning::TuneData& data() {
  static const tuning::TuneData d = [] {
    sim::SignalOptions o;
    o.seed = 11;
    o.logs = 6;
    o.duration_s = 60.0;
    return tuning::make_data(sim::GenerateSignals(o).logs);
  }();
  return d;
}

tuning::TuneOptions options() {
  tuning::TuneOptions o;
  o.fixed = tuning::parse_fixed("t1,t2");
  o.val_fraction = 1.0 / 3.0;
  o.seed = 5;
  return o;
}

void BM_ExactEvaluation(benchmark::State& state) {
  const tuning::TuneOptions o = options();
  const tuning::Split split = tuning::make_split(data().logs.size(), o.val_fraction, o.seed);
  for (auto _ : state) {
    benchmark::DoNotOptimize(tuning::evaluate(data(), split.train, o.prior, o));
  }
}
BENCHMARK(BM_ExactEvaluation)->Unit(benchmark::kMillisecond);

void BM_TuneRun(benchmark::State& state) {
  const tuning::TuneOptions o = options();
  for (auto _ : state) benchmark::DoNotOptimize(tuning::Tune(o, data()));
}
BENCHMARK(BM_TuneRun)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();

const std::filesystem::path kSource = DTEACH_SOURCE_DIR;

const tuning::TuneData& ci_data() {
  static const tuning::TuneData d = [] {
    const std::filesystem::path paths[] = {kSource / "datasets/ci"};
    return tuning::load_data(paths);
  }();
  return d;
}

/// Arguments: threads (0: all hardware threads), dedup on (1) or off (0).
void BM_TuneCi(benchmark::State& state) {
  tuning::TuneOptions o;
  o.prior = recognizer::load_params(kSource / "calibration/paper-dcra.yaml");
  o.seed = 1;
  o.threads = static_cast<int>(state.range(0));
  o.dedup_tolerance = state.range(1) != 0 ? tuning::TuneOptions{}.dedup_tolerance : 0.0;
  (void)ci_data();
  double cpu = 0.0;
  long long evaluations = 0;
  for (auto _ : state) {
    const std::clock_t c0 = std::clock();
    const tuning::TuneSummary s = tuning::Tune(o, ci_data());
    cpu += static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    evaluations = s.exact_evaluations;
    benchmark::DoNotOptimize(s.tuned);
  }
  state.counters["cpu_s"] = cpu / static_cast<double>(state.iterations());
  state.counters["exact_evaluations"] = static_cast<double>(evaluations);
  state.counters["threads"] =
      o.threads > 0 ? o.threads
                    : static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
}
BENCHMARK(BM_TuneCi)
    ->ArgNames({"threads", "dedup"})
    ->Args({1, 0})
    ->Args({1, 1})
    ->Args({0, 1})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
