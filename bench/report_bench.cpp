// `dteach report` page size and generation time against log length (docs/report.md).
//
// One 7-joint 1 kHz log per length (1, 10, 60 min), streamed into a temporary HDF5 file removed
// at exit: t, q, dq, tau_ext and state, sensor noise everywhere (0.02 Nm, 0.002 rad/s), a
// teaching session's pattern: every 60 s a double tap on joint 4 (recognized) and, 30 s later, a
// single tap (a rejected candidate). That is 2 candidates a minute, each kept at full resolution
// for +-1 s: the part of a page that grows with the log.
//
//  BM_Page/M: report::build_page on the M-minute log. Counters: MB (page size), rows (decimated
//             rows embedded), candidates.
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

/// The log of `minutes` minutes, written once.
fs::path log_file(int minutes) {
  static std::map<int, fs::path> made;
  if (auto it = made.find(minutes); it != made.end()) return it->second;
  const fs::path file = scratch() / ("log_" + std::to_string(minutes) + ".h5");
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
      const double m = std::fmod(t, 60.0);
      for (int j = 0; j < kDof; ++j) {
        b[Channel::q](i, j) = 0.1 * j;
        b[Channel::dq](i, j) = 0.002 * noise(rng);
        b[Channel::tau_ext](i, j) = 0.02 * noise(rng);
      }
      b[Channel::tau_ext](i, 3) += pulse(m, 10.0, 6.0) + pulse(m, 10.2, 6.0) + pulse(m, 40.0, 6.0);
      b.state[i] = 1;  // locked
    }
    w.append(b);
  }
  w.end_log({});
  w.commit();
  made[minutes] = file;
  return file;
}

void BM_Page(benchmark::State& state) {
  const int minutes = static_cast<int>(state.range(0));
  const fs::path file = log_file(minutes);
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
  state.counters["candidates"] = static_cast<double>(st.candidates);
  state.counters["samples"] = static_cast<double>(st.samples);
}
BENCHMARK(BM_Page)->Arg(1)->Arg(10)->Arg(60)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
