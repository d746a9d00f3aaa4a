// Scoring pipeline cost relative to just reading the log (target: score within 2x of read).
// Limit: BM_ReadAll, reading the same file (counter x_read of BM_Score: <= 2).
//
// Writes once per setting, into a temporary directory removed at exit, one HDF5 file (range(0) =
// the deflate level with shuffle: 4 = the old default, 1 = today's default) holding one 7-joint log of DTEACH_BENCH_SAMPLES
// samples (default 10^7 = 2.8 h at 1 kHz): t, q, dq, tau_ext and state, sensor noise everywhere,
// a labelled double tap every 4 s (receptor joint cycling 1..7) and a labelled single tap every 8 s.
//
//  BM_ReadAll: log::open_log + next() in 65536-row blocks over every dataset; counter file_MB.
//  BM_Score:   scoring::score on the same file (read + state timeline + recognizer + matching).
//              Counter x_read = this run's time / median BM_ReadAll time of this process.
//
// Run: bench_score --benchmark_repetitions=3 (BM_ReadAll's repetitions all run before BM_Score's,
// which is what x_read relies on; do not use --benchmark_enable_random_interleaving).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "dteach/log/io.hpp"
#include "dteach/scoring/scoring.hpp"

namespace {

namespace fs = std::filesystem;
using dteach::log::BehaviorState;
using dteach::log::Channel;
using dteach::log::Index;

constexpr int kDof = 7;
constexpr Index kDefaultSamples = 10'000'000;
constexpr Index kBlockRows = 65536;
constexpr double kDt = 1e-3;         // 1 kHz
constexpr double kTapPeriod = 4.0;   // [s] one double tap per period, at kTapAt into it
constexpr double kTapAt = 1.0;
constexpr double kSingleAt = 3.0;    // single tap every other period
constexpr double kPulseWidth = 0.03; // [s] half-sine
constexpr double kTapGap = 0.2;      // [s] between the two taps, inside (t1, t2)

Index sample_count() {
  const char* env = std::getenv("DTEACH_BENCH_SAMPLES");
  if (env == nullptr || *env == '\0') return kDefaultSamples;
  char* end = nullptr;
  const long long v = std::strtoll(env, &end, 10);
  if (*end != '\0' || v < 1) {
    std::fprintf(stderr, "DTEACH_BENCH_SAMPLES='%s' is not a positive integer; using %lld\n", env,
                 static_cast<long long>(kDefaultSamples));
    return kDefaultSamples;
  }
  return static_cast<Index>(v);
}

double half_sine(double t, double t0) {
  const double u = (t - t0) / kPulseWidth;
  return (u > 0.0 && u < 1.0) ? std::sin(std::numbers::pi * u) : 0.0;
}

class BenchFile {
 public:
  static BenchFile& instance(int deflate_level) {
    static std::map<int, std::unique_ptr<BenchFile>> files;
    auto& f = files[deflate_level];
    if (!f) f.reset(new BenchFile(deflate_level));
    return *f;
  }
  BenchFile(const BenchFile&) = delete;
  BenchFile& operator=(const BenchFile&) = delete;
  ~BenchFile() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  [[nodiscard]] const fs::path& path() const noexcept { return path_; }
  [[nodiscard]] Index samples() const noexcept { return samples_; }
  /// Median wall time of the BM_ReadAll runs so far [s]; 0 when none ran.
  [[nodiscard]] double median_read_s() const {
    if (read_s_.empty()) return 0.0;
    std::vector<double> v = read_s_;
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 == 1 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2.0;
  }
  void record_read(double seconds) { read_s_.push_back(seconds); }

 private:
  explicit BenchFile(int deflate_level)
      : dir_(fs::temp_directory_path() / ("dteach-bench-score-" + std::to_string(::getpid()) +
                                          "-deflate" + std::to_string(deflate_level))),
        path_(dir_ / "bench.h5"),
        deflate_level_(deflate_level),
        samples_(sample_count()) {
    fs::create_directories(dir_);
    write();
  }

  void write() const {
    using namespace dteach::log;
    Metadata meta;
    meta.name = "bench";
    meta.robot = "dcra";
    meta.dof = kDof;
    meta.nominal_rate_hz = 1.0 / kDt;
    meta.source = "bench_score synthetic, seed 7";
    Layout layout;
    layout.dof = kDof;
    layout.set_channel(Channel::tau_ext, true);
    layout.has_state = true;

    // Taps at twice the Table 2 first-peak threshold of their receptor joint, cross-talk of 10 %
    // on the others (below every threshold), so the recognizer sees real candidates.
    const std::array<double, kDof> c1 = {8, 8, 4, 4, 2, 2, 1};
    const double duration = static_cast<double>(samples_ - 1) * kDt;
    std::vector<Label> labels;
    for (long long k = 0;; ++k) {
      const double t0 = static_cast<double>(k) * kTapPeriod + kTapAt;
      if (t0 + 1.0 > duration) break;
      labels.push_back({LabelKind::double_tap, t0, t0 + kTapGap + kPulseWidth,
                        static_cast<int>(k % kDof) + 1});
      const double ts = static_cast<double>(k) * kTapPeriod + kSingleAt;
      if (k % 2 == 1 && ts + 1.0 < duration) {
        labels.push_back({LabelKind::single_tap, ts, ts + kPulseWidth, static_cast<int>(k % kDof) + 1});
      }
    }

    Hdf5Writer writer(path_, {.deflate_level = deflate_level_, .shuffle = deflate_level_ > 0});
    writer.begin_log(meta, layout);
    std::mt19937_64 rng(7);
    // Uniform noise from raw bits: cheap and identical on every platform (std::normal_distribution
    // is implementation-defined), so every machine benchmarks the same file.
    auto noise = [&rng] { return static_cast<double>(rng() >> 11) * 0x1.0p-53 - 0.5; };
    SampleBlock b;
    for (Index first = 0; first < samples_; first += kBlockRows) {
      const Index n = std::min(kBlockRows, samples_ - first);
      b.resize(layout, n);
      b.first = first;
      for (Index i = 0; i < n; ++i) {
        const double t = static_cast<double>(first + i) * kDt;
        b.t[i] = t;
        const double period = std::floor(t / kTapPeriod);
        const double ph = t - period * kTapPeriod;
        const auto k = static_cast<long long>(period);
        const int receptor = static_cast<int>(k % kDof);
        double pulse = half_sine(ph, kTapAt) + half_sine(ph, kTapAt + kTapGap);
        if (k % 2 == 1) pulse += half_sine(ph, kSingleAt);
        for (Index j = 0; j < kDof; ++j) {
          const double w = 2.0 * std::numbers::pi * (0.05 + 0.01 * static_cast<double>(j));
          const double gain = j == receptor ? 2.0 * c1[static_cast<std::size_t>(receptor)]
                                            : 0.1 * c1[static_cast<std::size_t>(j)];
          b[Channel::q](i, j) = 0.5 * std::sin(w * static_cast<double>(k)) + 1e-5 * noise();
          b[Channel::dq](i, j) = 1e-4 * noise();
          b[Channel::tau_ext](i, j) = gain * pulse + 0.05 * noise();
        }
        // The arm toggles locked <-> force_free after each double tap, as in the paper's Fig. 9.
        const bool toggled = ph >= kTapAt + kTapGap + 0.1;
        b.state[i] = static_cast<int>(((k % 2 == 0) != toggled) ? BehaviorState::locked
                                                                : BehaviorState::force_free);
      }
      writer.append(b);
    }
    writer.end_log(labels);
    writer.commit();
    std::fprintf(stderr, "bench_score: wrote %lld samples, %zu labels to %s (%.1f MB)\n",
                 static_cast<long long>(samples_), labels.size(), path_.c_str(),
                 static_cast<double>(fs::file_size(path_)) / 1e6);
  }

  fs::path dir_;
  fs::path path_;
  int deflate_level_;
  Index samples_;
  std::vector<double> read_s_;
};

/// The reader's chunk path: 1 = its own (libdeflate on all cores), 0 = HDF5's H5Dread as before.
void set_direct(bool on) {
  if (on) {
    ::unsetenv("DTEACH_HDF5_DIRECT_CHUNKS");
  } else {
    ::setenv("DTEACH_HDF5_DIRECT_CHUNKS", "0", 1);
  }
}

/// range(0): deflate level of the file (4 = the old default, 1 = today's); range(1): chunk path.
void BM_ReadAll(benchmark::State& state) {
  BenchFile& file = BenchFile::instance(static_cast<int>(state.range(0)));
  set_direct(state.range(1) != 0);
  const dteach::log::LogRef ref{file.path(), "bench", dteach::log::Format::hdf5};
  dteach::log::SampleBlock b;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    auto reader = dteach::log::open_log(ref);
    Index rows = 0;
    while (reader->next(b, kBlockRows)) {
      rows += b.rows();
      benchmark::DoNotOptimize(b[Channel::tau_ext].data());
      benchmark::DoNotOptimize(b.state.data());
    }
    file.record_read(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    if (rows != file.samples()) {
      state.SkipWithError("read fewer samples than written");
      break;
    }
  }
  set_direct(true);
  state.SetItemsProcessed(state.iterations() * file.samples());
  state.counters["file_MB"] = static_cast<double>(fs::file_size(file.path())) / 1e6;
}
BENCHMARK(BM_ReadAll)
    ->ArgNames({"deflate", "direct"})
    ->Args({4, 0})
    ->Args({1, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);

void BM_Score(benchmark::State& state) {
  BenchFile& file = BenchFile::instance(static_cast<int>(state.range(0)));
  set_direct(state.range(1) != 0);
  const std::vector<fs::path> paths{file.path()};
  const dteach::recognizer::Params params;  // Table 2
  const dteach::scoring::ScoreOptions options;
  dteach::scoring::ScoreSummary summary;
  double seconds = 0.0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    summary = dteach::scoring::score(paths, params, options);
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    benchmark::DoNotOptimize(summary.total.tp);
  }
  set_direct(true);
  state.SetItemsProcessed(state.iterations() * file.samples());
  state.counters["TP"] = static_cast<double>(summary.total.tp);
  state.counters["FP"] = static_cast<double>(summary.total.fp);
  state.counters["FN"] = static_cast<double>(summary.total.fn);
  state.counters["F1"] = summary.total.f1();
  const double read = file.median_read_s();
  if (read > 0.0) state.counters["x_read"] = seconds / read;
}
BENCHMARK(BM_Score)
    ->ArgNames({"deflate", "direct"})
    ->Args({4, 0})
    ->Args({1, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);

}  // namespace
