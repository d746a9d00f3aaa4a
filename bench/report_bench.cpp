// `dteach report` page size and generation time against log length (docs/report.md).
//
// One 7-joint 1 kHz log per length (1, 10, 60 min) and candidate rate, streamed into a
// temporary HDF5 file removed at exit: t, q, dq, tau_ext and state, sensor noise everywhere
// (0.02 Nm, 0.002 rad/s), a teaching session's pattern: C taps a minute on joint 4, evenly
// spaced, alternately a double tap (recognized) and a single tap (a rejected candidate). Each
// candidate is kept at full resolution for +-1 s: the part of a page that grows with the log.
// C = 2 is a calm session; C = 9 is the density of `dteach synth signals`' default mix (533
// candidates in its 1-hour log, docs/report.md).
//
//  BM_Page/M/C: report::build_page on the M-minute log with C candidates a minute. Counters:
//             MB (page size), rows (envelope rows plus full-resolution samples embedded),
//             window_rows (the full-resolution samples), candidates, samples.
//
// Run: bench_report (built with -DDTEACH_BUILD_BENCH=ON and uPlot installed by scripts/setup).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <numbers>
#include <random>
#include <string>
#include <utility>

#include "dteach/log/io.hpp"
#include "dteach/report/report.hpp"

namespace {

namespace fs = std::filesystem;
using dteach::log::Channel;
using dteach::log::Index;

constexpr int kDof = 7;
constexpr double kRate = 1000.0;

fs::path scratch() {
  static const fs::path dir = [] {
    fs::path d = fs::temp_directory_path() / ("dteach_report_bench_" + std::to_string(::getpid()));
    fs::create_directories(d);
    std::atexit([] {
      std::error_code ec;
      fs::remove_all(fs::temp_directory_path() / ("dteach_report_bench_" + std::to_string(::getpid())), ec);
    });
    return d;
  }();
  return dir;
}

double pulse(double t, double t0, double h) {
  const double w = 0.03;
  return (t >= t0 && t <= t0 + w) ? h * std::sin(std::numbers::pi * (t - t0) / w) : 0.0;
}

/// The log of `minutes` minutes with `per_minute` candidates a minute, written once.
fs::path log_file(int minutes, int per_minute) {
  static std::map<std::pair<int, int>, fs::path> made;
  if (auto it = made.find({minutes, per_minute}); it != made.end()) return it->second;
  const fs::path file =
      scratch() / ("log_" + std::to_string(minutes) + "_" + std::to_string(per_minute) + ".h5");
  dteach::log::Metadata meta;
  meta.name = "bench";
  meta.robot = "panda";
  meta.dof = kDof;
  meta.nominal_rate_hz = kRate;
  dteach::log::Layout layout;
  layout.dof = kDof;
  layout.set_channel(Channel::tau_ext, true);
  layout.has_state = true;
  dteach::log::Hdf5Writer w(file);
  w.begin_log(meta, layout);
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0.0, 1.0);
  const Index n = static_cast<Index>(minutes * 60 * kRate) + 1, block = 65536;
  dteach::log::SampleBlock b;
  for (Index first = 0; first < n; first += block) {
    const Index rows = std::min(block, n - first);
    b.resize(layout, rows);
    b.first = first;
    for (Index i = 0; i < rows; ++i) {
      const double t = static_cast<double>(first + i) / kRate;
      b.t[i] = t;
      // The k-th tap of the log starts at (k + 1/2) * period: a double tap when k is even.
      const double period = 60.0 / per_minute, k = std::floor(t / period);
      const double m = t - k * period - 0.5 * period;
      const bool twice = std::fmod(k, 2.0) == 0.0;
      for (int j = 0; j < kDof; ++j) {
        b[Channel::q](i, j) = 0.1 * j;
        b[Channel::dq](i, j) = 0.002 * noise(rng);
        b[Channel::tau_ext](i, j) = 0.02 * noise(rng);
      }
      b[Channel::tau_ext](i, 3) += pulse(m, 0.0, 6.0) + (twice ? pulse(m, 0.2, 6.0) : 0.0);
      b.state[i] = 1;  // locked
    }
    w.append(b);
  }
  w.end_log({});
  w.commit();
  made[{minutes, per_minute}] = file;
  return file;
}

void BM_Page(benchmark::State& state) {
  const int minutes = static_cast<int>(state.range(0));
  const fs::path file = log_file(minutes, static_cast<int>(state.range(1)));
  dteach::report::Options o;
  o.params.s = 0.1;
  o.params.e_v = 5.0;  // the sensor noise integrates to ~0.7 deg over s: not motion
  o.session_params = o.params;
  dteach::report::PageStats st;
  for (auto _ : state) {
    const auto page = dteach::report::build_page({dteach::report::classify(file)}, o);
    st = page.stats;
    benchmark::DoNotOptimize(page.html.data());
  }
  state.counters["MB"] = static_cast<double>(st.bytes) / 1e6;
  state.counters["rows"] = static_cast<double>(st.rows);
  state.counters["window_rows"] = static_cast<double>(st.window_rows);
  state.counters["candidates"] = static_cast<double>(st.candidates);
  state.counters["samples"] = static_cast<double>(st.samples);
}
BENCHMARK(BM_Page)
    ->Args({1, 2})
    ->Args({10, 2})
    ->Args({60, 2})
    ->Args({60, 9})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

}  // namespace
