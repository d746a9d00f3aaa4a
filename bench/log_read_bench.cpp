// Streaming read throughput of HDF5 format v1 logs (LogReader::next), by block size.
//
// Writes one 7-joint log (t, q, dq, tau_ext) of DTEACH_BENCH_SAMPLES samples (default 10^7,
// 1.76 GB of doubles) once per compression setting into a temporary directory, streaming so the
// writer holds one block, and removes the directory at exit. Bytes/s counts the decoded doubles
// a reader hands out (176 B per sample), not the compressed bytes on disk.
#include <benchmark/benchmark.h>
#include <unistd.h>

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

#include "dteach/log/io.hpp"

namespace {

namespace fs = std::filesystem;
using dteach::log::Channel;
using dteach::log::Index;

constexpr int kDof = 7;
constexpr Index kDefaultSamples = 10'000'000;
constexpr std::int64_t kBytesPerSample = static_cast<std::int64_t>(sizeof(double)) * (1 + 3 * kDof);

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

/// The temporary directory and the benchmark files in it, created on first use.
class BenchFiles {
 public:
  static BenchFiles& instance() {
    static BenchFiles files;
    return files;
  }
  BenchFiles(const BenchFiles&) = delete;
  BenchFiles& operator=(const BenchFiles&) = delete;
  ~BenchFiles() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  [[nodiscard]] Index samples() const noexcept { return samples_; }

  /// Path of the file written with `deflate_level` (shuffle on when compressing).
  const fs::path& file(int deflate_level) {
    auto it = files_.find(deflate_level);
    if (it == files_.end()) {
      const fs::path p = dir_ / ("bench-deflate" + std::to_string(deflate_level) + ".h5");
      write(p, deflate_level);
      it = files_.emplace(deflate_level, p).first;
    }
    return it->second;
  }

 private:
  BenchFiles()
      : dir_(fs::temp_directory_path() / ("dteach-bench-log-read-" + std::to_string(::getpid()))),
        samples_(sample_count()) {
    fs::create_directories(dir_);
  }

  /// A 1 kHz recording: smooth joint motion with sensor noise (noise is what limits deflate on
  /// real logs, so pure sinusoids would flatter the compressed case).
  void write(const fs::path& p, int deflate_level) const {
    using namespace dteach::log;
    Metadata meta;
    meta.name = "bench";
    meta.robot = "panda";
    meta.dof = kDof;
    meta.nominal_rate_hz = 1000.0;
    meta.source = "bench_log_read synthetic";
    Layout layout;
    layout.dof = kDof;
    layout.set_channel(Channel::tau_ext, true);

    Hdf5WriteOptions options;
    options.deflate_level = deflate_level;
    options.shuffle = deflate_level > 0;
    Hdf5Writer writer(p, options);
    writer.begin_log(meta, layout);
    std::mt19937_64 rng(42);
    std::normal_distribution<double> noise(0.0, 1.0);
    constexpr Index kBlock = 65536;
    SampleBlock b;
    for (Index first = 0; first < samples_; first += kBlock) {
      const Index n = std::min(kBlock, samples_ - first);
      b.resize(layout, n);
      for (Index i = 0; i < n; ++i) {
        const double t = static_cast<double>(first + i) * 1e-3;
        b.t[i] = t;
        for (Index j = 0; j < kDof; ++j) {
          const double w = 2.0 * std::numbers::pi * (0.1 + 0.05 * static_cast<double>(j));
          b[Channel::q](i, j) = 0.8 * std::sin(w * t) + 1e-5 * noise(rng);
          b[Channel::dq](i, j) = 0.8 * w * std::cos(w * t) + 1e-3 * noise(rng);
          b[Channel::tau_ext](i, j) = 0.05 * noise(rng);
        }
      }
      writer.append(b);
    }
    writer.end_log({});
    writer.commit();
    std::fprintf(stderr, "bench_log_read: wrote %lld samples to %s (%.1f MB)\n",
                 static_cast<long long>(samples_), p.c_str(),
                 static_cast<double>(fs::file_size(p)) / 1e6);
  }

  fs::path dir_;
  Index samples_;
  std::map<int, fs::path> files_;
};

/// range(0): block size [samples]; range(1): deflate level of the file (0 = uncompressed).
void BM_Hdf5StreamRead(benchmark::State& state) {
  BenchFiles& files = BenchFiles::instance();
  const Index block = static_cast<Index>(state.range(0));
  const fs::path& path = files.file(static_cast<int>(state.range(1)));
  const dteach::log::LogRef ref{path, "bench", dteach::log::Format::hdf5};
  dteach::log::SampleBlock b;
  for (auto _ : state) {
    auto reader = dteach::log::open_log(ref);
    Index rows = 0;
    while (reader->next(b, block)) {
      rows += b.rows();
      benchmark::DoNotOptimize(b[Channel::tau_ext].data());
    }
    if (rows != files.samples()) {
      state.SkipWithError("read fewer samples than written");
      break;
    }
  }
  state.SetItemsProcessed(state.iterations() * files.samples());
  state.SetBytesProcessed(state.iterations() * files.samples() * kBytesPerSample);
  state.counters["file_MB"] = static_cast<double>(fs::file_size(path)) / 1e6;
}

BENCHMARK(BM_Hdf5StreamRead)
    ->ArgNames({"block", "deflate"})
    ->Args({4096, 4})
    ->Args({65536, 4})
    ->Args({4096, 0})
    ->Args({65536, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
