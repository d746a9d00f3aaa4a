// Step throughput of the behaviour state machines (libs/behavior): one host sample through the
// recognizer and the teaching (Fig. 10) or playback (Fig. 11) machine, 7 joints. The input is a
// pre-built 100 Hz stream (double taps, pushes, a moving arm) so only step() is timed.
#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "dteach/behavior/playback.hpp"
#include "dteach/behavior/teaching.hpp"

namespace {

using dteach::JointVector;

struct Stream {
  std::vector<double> t, q, dq, f;  // n, n x 7
};

Stream make_stream(int n) {
  Stream s;
  for (int i = 0; i < n; ++i) {
    const double t = 0.01 * i;
    s.t.push_back(t);
    const double phase = std::fmod(t, 6.0);
    for (int j = 0; j < 7; ++j) {
      s.q.push_back(0.1 * std::sin(0.5 * t + j));
      s.dq.push_back(0.05 * std::cos(0.5 * t + j));
      double f = 0.0;
      // A double tap on joint 4 every 6 s, a push on joint 1 between them.
      if (j == 3 && (phase < 0.04 || (phase > 0.2 && phase < 0.24)))
        f = 20.0 * std::sin(std::numbers::pi * std::fmod(phase, 0.2) / 0.04);
      if (j == 0 && phase > 2.0 && phase < 3.0) f = 5.0;
      s.f.push_back(f);
    }
  }
  return s;
}

void BM_TeachingStep(benchmark::State& state) {
  const Stream s = make_stream(60000);
  dteach::behavior::TeachingParams p;
  p.max_points = 100000;
  dteach::behavior::TeachingMachine m(p, 7);
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& o = m.step({s.t[i], {&s.q[7 * i], 7}, {&s.dq[7 * i], 7}, {&s.f[7 * i], 7}});
    benchmark::DoNotOptimize(o.state);
    if (++i == s.t.size()) {
      state.PauseTiming();
      m = dteach::behavior::TeachingMachine(p, 7);
      i = 0;
      state.ResumeTiming();
    }
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_TeachingStep);

void BM_PlaybackStep(benchmark::State& state) {
  const Stream s = make_stream(60000);
  dteach::behavior::Trajectory tr;
  const int n = 60001;  // as long as the stream: it tracks all the time
  tr.t.resize(n);
  tr.q.resize(n, 7);
  tr.dq = dteach::SampleMatrix::Zero(n, 7);
  tr.tau_ext = dteach::SampleMatrix::Zero(n, 7);
  for (int i = 0; i < n; ++i) {
    tr.t[i] = 0.01 * i;
    for (int j = 0; j < 7; ++j) tr.q(i, j) = 0.1 * std::sin(0.01 * i + j);
  }
  dteach::behavior::PlaybackParams p;
  if (state.range(0) == 1) p.mode = dteach::behavior::PlaybackMode::via_point;
  // Thresholds out of reach: every step is a tracking step (the common case), the taps and
  // pushes still go through the recognizer.
  p.collision_threshold.assign(7, 1e9);
  dteach::behavior::PlaybackMachine m(p, tr);
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& o = m.step({s.t[i], {&s.q[7 * i], 7}, {&s.dq[7 * i], 7}, {&s.f[7 * i], 7}, false});
    benchmark::DoNotOptimize(o.q_set.data());
    if (++i == s.t.size()) {
      state.PauseTiming();
      m = dteach::behavior::PlaybackMachine(p, tr);
      i = 0;
      state.ResumeTiming();
    }
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PlaybackStep)->Arg(0)->Arg(1);

}  // namespace
