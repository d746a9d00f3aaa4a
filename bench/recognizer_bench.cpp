// Recognizer alone, in memory, 7 joints: samples per second through Recognizer::step() (target,
// issue 19: >= 35 M/s) and Recognizer::step_block() (>= 100 M/s and >= 85 % of the memory bound,
// a pass that only sums the same 120 B/sample arrays: the most any pass over them can do here).
// Limit: the faster of BM_MemoryBound (a prefetching sum of the same arrays) and
//   BM_MemoryBoundPlain (the same without prefetch): block path >= 85 % of it
//   (BM_RecognizerBlockToBound/period_s:2's ratio_median, measured pass by pass; period_s:10 is
//   the same log with one candidate in 5 s instead of one a second).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "dteach/recognizer/recognizer.hpp"

namespace {

using dteach::recognizer::Params;
using dteach::recognizer::Recognizer;

constexpr int kDof = 7;

// 1 kHz log, sensor noise everywhere, a double tap every 2 s and a single tap in between, so the
// benchmark exercises every phase rather than only the idle fast path.
struct Data {
  std::vector<double> t, dq, f;
  size_t n = 0;
};

/// The log with its taps repeated every `period` seconds [s] (the double tap at 0.5 and 0.7 s,
/// the single one at 1.5 s of each period): two candidates per period.
Data make_data(double period) {
  Data x;
  x.n = 1 << 20;
  x.t.resize(x.n);
  x.dq.resize(x.n * kDof);
  x.f.resize(x.n * kDof);
  std::mt19937_64 rng(1);
  auto noise = [&] { return (static_cast<double>(rng() >> 11) * 0x1.0p-53 - 0.5) * 0.1; };
  for (size_t i = 0; i < x.n; ++i) {
    const double t = 0.001 * static_cast<double>(i);
    x.t[i] = t;
    const double ph = std::fmod(t, period);
    double tap = 0.0;
    for (double c : {0.5, 0.7, 1.5}) {
      const double u = (ph - c + 0.015) / 0.03;
      if (u > 0 && u < 1) tap += 10.0 * std::sin(std::numbers::pi * u);
    }
    for (int j = 0; j < kDof; ++j) {
      x.dq[i * kDof + static_cast<size_t>(j)] = 0.01 * noise();
      x.f[i * kDof + static_cast<size_t>(j)] = noise() + (j == 3 ? tap : 0.2 * tap);
    }
  }
  return x;
}

/// One candidate a second: every benchmark's log but BlockToBound/period_s:10.
const Data& data() {
  static const Data d = make_data(2.0);
  return d;
}

void BM_RecognizerStep(benchmark::State& state) {
  const Data& d = data();
  Recognizer r(Params{}, kDof);
  size_t events = 0;
  double t_offset = 0.0;
  for (auto _ : state) {
    for (size_t i = 0; i < d.n; ++i) {
      const dteach::recognizer::Sample s{d.t[i] + t_offset,
                                         std::span<const double>(&d.dq[i * kDof], kDof),
                                         std::span<const double>(&d.f[i * kDof], kDof)};
      if (auto e = r.step(s)) {
        ++events;
        benchmark::DoNotOptimize(e);
      }
    }
    t_offset += 0.001 * static_cast<double>(d.n);  // keep time increasing across iterations
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(d.n));
  state.counters["events_per_pass"] =
      static_cast<double>(events) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_RecognizerStep)->Unit(benchmark::kMillisecond);

// The block path over 65536-row blocks, as scoring::recognize reads logs.
/// One pass over the log, handed to step_block in blocks of 65536 rows.
void run_blocks(Recognizer& r, const Data& d, std::vector<dteach::recognizer::Event>& events) {
  constexpr size_t kBlock = 65536;
  for (size_t b = 0; b < d.n; b += kBlock) {
    const size_t rows = std::min(kBlock, d.n - b);
    r.step_block({std::span<const double>(&d.t[b], rows),
                  std::span<const double>(&d.dq[b * kDof], rows * kDof),
                  std::span<const double>(&d.f[b * kDof], rows * kDof)},
                 events);
  }
}

void BM_RecognizerBlock(benchmark::State& state) {
  const Data& d = data();
  Recognizer r(Params{}, kDof);
  std::vector<dteach::recognizer::Event> events;
  events.reserve(4096);
  size_t total = 0;
  for (auto _ : state) {
    r.reset();  // the timestamps start over each pass
    events.clear();
    run_blocks(r, d, events);
    total += events.size();
    benchmark::DoNotOptimize(events.data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(d.n));
  state.counters["events_per_pass"] =
      static_cast<double>(total) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_RecognizerBlock)->Unit(benchmark::kMillisecond);

/// The log folded under every c1, as BM_RecognizerBlockIdle reads it.
const Data& idle_data() {
  static const Data d = [] {
    Data x = data();
    for (double& v : x.f) v = std::fmod(v, 0.9);
    return x;
  }();
  return d;
}

// The same log with every |tau_ext| folded under 0.9 Nm (below every c1): the block path's idle
// scan alone, with no candidate, replay or state machine row.
void BM_RecognizerBlockIdle(benchmark::State& state) {
  const Data& d = idle_data();
  Recognizer r(Params{}, kDof);
  std::vector<dteach::recognizer::Event> events;
  for (auto _ : state) {
    r.reset();
    run_blocks(r, d, events);
    benchmark::DoNotOptimize(events.data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(d.n));
  state.counters["events_per_pass"] = static_cast<double>(events.size());
}
BENCHMARK(BM_RecognizerBlockIdle)->Unit(benchmark::kMillisecond);

// The candidates' own cost, out of memory's way: the first 2^15 rows of the log (32 s, 33
// candidates, 3.8 MB: in the last-level cache) passed over again and again, with the taps
// (state.range(0) = 1) and folded idle (0). The difference over the candidates is what each one
// costs on top of the scan: ns_per_event of the first minus the second, times 33 / events.
void BM_RecognizerBlockInCache(benchmark::State& state) {
  constexpr size_t kRows = 1 << 15;
  const Data& d = state.range(0) == 1 ? data() : idle_data();
  Recognizer r(Params{}, kDof);
  std::vector<dteach::recognizer::Event> events;
  events.reserve(4096);
  for (auto _ : state) {
    r.reset();
    events.clear();
    r.step_block({std::span<const double>(d.t.data(), kRows),
                  std::span<const double>(d.dq.data(), kRows * kDof),
                  std::span<const double>(d.f.data(), kRows * kDof)},
                 events);
    benchmark::DoNotOptimize(events.data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(kRows));
  state.counters["events_per_pass"] = static_cast<double>(events.size());
}
BENCHMARK(BM_RecognizerBlockInCache)->ArgName("taps")->Arg(1)->Arg(0)->Unit(benchmark::kMicrosecond);

// The memory bound: one pass summing t, dq and tau_ext (independent accumulators so the adds
// vectorize and overlap; nothing else is computed). It reads exactly the bytes the block path
// must read, 8 + 2 * 7 * 8 = 120 B per sample: the block path reads every t, dq and tau_ext value
// once in its scan (dq for the finiteness of ||dq||^2, which decides whether step() would skip
// the row), plus, from cache, the last s seconds again when it rebuilds the window. Each array is
// summed on its own, with and without a software prefetch kAhead values ahead as the block
// path's scan has (with it, the scan passed the plain sum on some runs).
template <bool kPrefetch>
double sum(const std::vector<double>& x) {
  constexpr size_t kAhead = 1024;  // [values]: 8 KiB
  double a[8] = {};
  size_t i = 0;
  for (; i + 8 <= x.size(); i += 8) {
    if constexpr (kPrefetch) {
      if (i + kAhead < x.size()) __builtin_prefetch(&x[i + kAhead]);
    }
    for (size_t k = 0; k < 8; ++k) a[k] += x[i + k];
  }
  for (; i < x.size(); ++i) a[0] += x[i];
  return ((a[0] + a[1]) + (a[2] + a[3])) + ((a[4] + a[5]) + (a[6] + a[7]));
}

template <bool kPrefetch>
void memory_bound(benchmark::State& state) {
  const Data& d = data();
  for (auto _ : state) {
    double s = sum<kPrefetch>(d.t) + sum<kPrefetch>(d.dq) + sum<kPrefetch>(d.f);
    benchmark::DoNotOptimize(s);
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(d.n));
}

/// The prefetching sum; the bound the block path is held to (issue 19: >= 85 %) is the faster
/// of this one and the plain one (neither wins on every run).
void BM_MemoryBound(benchmark::State& state) { memory_bound<true>(state); }
BENCHMARK(BM_MemoryBound)->Unit(benchmark::kMillisecond);
/// The same sum left to the hardware prefetcher (the bound as first defined).
void BM_MemoryBoundPlain(benchmark::State& state) { memory_bound<false>(state); }
BENCHMARK(BM_MemoryBoundPlain)->Unit(benchmark::kMillisecond);

// Issue 19's criterion as one figure: the block path against the bound pass by pass. Each
// iteration runs the prefetching sum, the plain sum and the block path over the log in turn; the
// block path's rate over the faster sum's is that turn's ratio, and the median over 30 turns is
// reported (ratio_median, with the quartiles), so that the machine's drift between the benchmarks
// above cancels; the time column is the block passes' alone. Where the arrays lie in memory
// still moves the ratio from one process to the next (docs/recognizer.md, "Cost").
void BM_RecognizerBlockToBound(benchmark::State& state) {
  // period_s:10 is the same log with its taps five times rarer (one candidate in 5 s), so that
  // the table shows what the candidates' density does to the ratio; issue 19's figure is
  // period_s:2's.
  static const Data sparse = make_data(10.0);
  const Data& d = state.range(0) == 10 ? sparse : data();
  Recognizer r(Params{}, kDof);
  std::vector<dteach::recognizer::Event> events;
  events.reserve(4096);
  std::vector<double> ratios;
  double sink = 0.0;
  using Clock = std::chrono::steady_clock;
  const auto seconds = [](Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double>(b - a).count();
  };
  for (auto _ : state) {
    const auto t0 = Clock::now();
    sink += sum<true>(d.t) + sum<true>(d.dq) + sum<true>(d.f);
    const auto t1 = Clock::now();
    sink += sum<false>(d.t) + sum<false>(d.dq) + sum<false>(d.f);
    const auto t2 = Clock::now();
    r.reset();
    events.clear();
    run_blocks(r, d, events);
    const auto t3 = Clock::now();
    benchmark::DoNotOptimize(events.data());
    ratios.push_back(std::min(seconds(t0, t1), seconds(t1, t2)) / seconds(t2, t3));
    state.SetIterationTime(seconds(t2, t3));
  }
  benchmark::DoNotOptimize(sink);
  std::sort(ratios.begin(), ratios.end());
  const std::size_t m = ratios.size();
  state.counters["ratio_median"] = ratios[m / 2];
  state.counters["ratio_q1"] = ratios[m / 4];
  state.counters["ratio_q3"] = ratios[(3 * m) / 4];
}
BENCHMARK(BM_RecognizerBlockToBound)
    ->ArgName("period_s")
    ->Arg(2)
    ->Arg(10)
    ->Iterations(30)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace
