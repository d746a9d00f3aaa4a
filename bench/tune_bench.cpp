// Recognizer tuning: cost of one exact evaluation (recognizer + scoring over the training split)
// against one whole tuning run, on six 60 s logs of the signal-level generator (seed 11). The
// ratio is what makes "fewer exact evaluations" matter.
#include <benchmark/benchmark.h>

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
BENCHMARK(BM_TuneRun)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
