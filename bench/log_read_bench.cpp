// Streaming read throughput of HDF5 format v1 and CSV logs (LogReader::next), by block size.
// Limit: the uncompressed read (deflate:0 rows) for HDF5, BM_CsvFromCharsLimit for CSV; target: the
//   default (deflate:1, direct:1) >= 2x the old (deflate:4, direct:0) on the long log.
//
// Writes one 7-joint log (t, q, dq, tau_ext) of DTEACH_BENCH_SAMPLES samples (default 10^7,
// 1.76 GB of doubles) once per compression setting into a temporary directory, streaming so the
// writer holds one block, and removes the directory at exit. Bytes/s counts the decoded doubles
// a reader hands out (176 B per sample), not the compressed bytes on disk.
//
// CSV: the same signals for DTEACH_BENCH_CSV_SAMPLES samples (default 5 x 10^5, about 230 MB of
// text; .csv and .csv.gz), read through LogReader::next. BM_CsvFromCharsLimit is the limit of any
// CSV reader on this machine: std::from_chars over the same text held in memory, every cell, no
// checks or stores. items/s are samples/s in every benchmark.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <charconv>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <filesystem>
#include <map>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "dteach/log/io.hpp"

namespace {

namespace fs = std::filesystem;
using dteach::log::Channel;
using dteach::log::Index;

constexpr int kDof = 7;
constexpr Index kDefaultSamples = 10'000'000;
constexpr Index kDefaultCsvSamples = 500'000;
constexpr std::int64_t kBytesPerSample = static_cast<std::int64_t>(sizeof(double)) * (1 + 3 * kDof);

Index sample_count(const char* name = "DTEACH_BENCH_SAMPLES", Index fallback = kDefaultSamples) {
  const char* env = std::getenv(name);
  if (env == nullptr || *env == '\0') return fallback;
  char* end = nullptr;
  const long long v = std::strtoll(env, &end, 10);
  if (*end != '\0' || v < 1) {
    std::fprintf(stderr, "%s='%s' is not a positive integer; using %lld\n", name, env,
                 static_cast<long long>(fallback));
    return fallback;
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

  [[nodiscard]] Index csv_samples() const noexcept { return csv_samples_; }

  /// The CSV file of the benchmark signals, gzip-compressed when `gz` (written on first use).
  const fs::path& csv_file(bool gz) {
    fs::path& p = gz ? csv_gz_ : csv_;
    if (p.empty()) {
      const fs::path target = dir_ / (gz ? "bench.csv.gz" : "bench.csv");
      write_csv_file(target, gz);
      p = target;
    }
    return p;
  }

  /// Path of the file written with `deflate_level` (shuffle on when compressing) in chunks of
  /// `chunk_rows` rows.
  const fs::path& file(int deflate_level, Index chunk_rows) {
    const auto key = std::pair{deflate_level, chunk_rows};
    auto it = files_.find(key);
    if (it == files_.end()) {
      const fs::path p = dir_ / ("bench-deflate" + std::to_string(deflate_level) + "-chunk" +
                                 std::to_string(chunk_rows) + ".h5");
      write(p, deflate_level, chunk_rows);
      it = files_.emplace(key, p).first;
    }
    return it->second;
  }

 private:
  BenchFiles()
      : dir_(fs::temp_directory_path() / ("dteach-bench-log-read-" + std::to_string(::getpid()))),
        samples_(sample_count()),
        csv_samples_(sample_count("DTEACH_BENCH_CSV_SAMPLES", kDefaultCsvSamples)) {
    fs::create_directories(dir_);
  }

  static dteach::log::Metadata bench_meta() {
    dteach::log::Metadata meta;
    meta.name = "bench";
    meta.robot = "panda";
    meta.dof = kDof;
    meta.nominal_rate_hz = 1000.0;
    meta.source = "bench_log_read synthetic";
    return meta;
  }
  static dteach::log::Layout bench_layout() {
    dteach::log::Layout layout;
    layout.dof = kDof;
    layout.set_channel(Channel::tau_ext, true);
    return layout;
  }

  /// Fills `b` with samples [first, first + n) of the benchmark signals.
  static void fill(dteach::log::SampleBlock& b, Index first, Index n, std::mt19937_64& rng) {
    std::normal_distribution<double> noise(0.0, 1.0);
    b.resize(bench_layout(), n);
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
  }

  void write_csv_file(const fs::path& p, bool gz) const {
    using namespace dteach::log;
    if (gz) {
      // gzip of the plain file, as a user would compress a recording.
      const fs::path& plain = const_cast<BenchFiles*>(this)->csv_file(false);
      const std::string cmd = "gzip -4 -c '" + plain.string() + "' > '" + p.string() + "'";
      if (std::system(cmd.c_str()) != 0) std::fprintf(stderr, "bench_log_read: %s failed\n", cmd.c_str());
    } else {
      CsvWriter writer(p, bench_meta(), bench_layout());
      std::mt19937_64 rng(42);
      SampleBlock b;
      constexpr Index kBlock = 65536;
      for (Index first = 0; first < csv_samples_; first += kBlock) {
        fill(b, first, std::min(kBlock, csv_samples_ - first), rng);
        writer.append(b);
      }
      writer.commit({});
    }
    std::fprintf(stderr, "bench_log_read: wrote %lld samples to %s (%.1f MB)\n",
                 static_cast<long long>(csv_samples_), p.c_str(),
                 static_cast<double>(fs::file_size(p)) / 1e6);
  }

  /// A 1 kHz recording: smooth joint motion with sensor noise (noise is what limits deflate on
  /// real logs, so pure sinusoids would flatter the compressed case).
  void write(const fs::path& p, int deflate_level, Index chunk_rows) const {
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
    options.chunk_rows = chunk_rows;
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
  Index csv_samples_;
  std::map<std::pair<int, Index>, fs::path> files_;
  fs::path csv_;
  fs::path csv_gz_;
};

/// Streams the log at `ref` (of `samples` samples) once per iteration in blocks of `block`.
void stream_read(benchmark::State& state, const dteach::log::LogRef& ref, Index samples,
                 Index block) {
  dteach::log::SampleBlock b;
  for (auto _ : state) {
    auto reader = dteach::log::open_log(ref);
    Index rows = 0;
    while (reader->next(b, block)) {
      rows += b.rows();
      benchmark::DoNotOptimize(b[Channel::tau_ext].data());
    }
    if (rows != samples) {
      state.SkipWithError("read fewer samples than written");
      break;
    }
  }
  state.SetItemsProcessed(state.iterations() * samples);
  state.SetBytesProcessed(state.iterations() * samples * kBytesPerSample);
  state.counters["file_MB"] = static_cast<double>(fs::file_size(ref.file)) / 1e6;
}

/// The reader's chunk path: 1 = its own (H5Dread_chunk, libdeflate, all cores), 0 = HDF5's
/// H5Dread, as every reader before it (DTEACH_HDF5_DIRECT_CHUNKS=0).
void set_direct(bool on) {
  if (on) {
    ::unsetenv("DTEACH_HDF5_DIRECT_CHUNKS");
  } else {
    ::setenv("DTEACH_HDF5_DIRECT_CHUNKS", "0", 1);
  }
}

/// range(0): block size [samples]; range(1): deflate level of the file with shuffle (4 = the old
/// default, 1 = today's, 0 = uncompressed); range(2): 1 = the direct chunk path, 0 = H5Dread;
/// range(3): chunk rows. The old default read as before is {65536, 4, 0, 4096}; today's is
/// {65536, 1, 1, 4096}. Counter file_MB = the file's size.
void BM_Hdf5StreamRead(benchmark::State& state) {
  BenchFiles& files = BenchFiles::instance();
  const fs::path& path =
      files.file(static_cast<int>(state.range(1)), static_cast<Index>(state.range(3)));
  set_direct(state.range(2) != 0);
  stream_read(state, {path, "bench", dteach::log::Format::hdf5}, files.samples(),
              static_cast<Index>(state.range(0)));
  set_direct(true);
}

BENCHMARK(BM_Hdf5StreamRead)
    ->ArgNames({"block", "deflate", "direct", "chunk"})
    ->Args({65536, 4, 0, 4096})
    ->Args({65536, 4, 1, 4096})
    ->Args({65536, 1, 0, 4096})
    ->Args({65536, 1, 1, 4096})
    ->Args({65536, 1, 1, 65536})
    ->Args({4096, 4, 0, 4096})
    ->Args({4096, 1, 1, 4096})
    ->Args({65536, 0, 0, 4096})
    ->Args({65536, 0, 1, 4096})
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()  // the CPU column counts the decoding workers too
    ->UseRealTime();

/// A dataset of many short logs, as `synth dataset` writes: 200 logs of 2001 samples (20 s at
/// 100 Hz; t, q, dq, tau_ext, state, 4 labels each). range(0) = 0: the old default (shuffle +
/// deflate 4, 4096-row chunks whatever the log's length); 1: today's (shuffle + deflate 1, chunks
/// capped at the log's length). Every log opened (header, labels) and streamed in 65536-row blocks.
const fs::path& dataset_file(bool new_default) {
  using namespace dteach::log;
  static std::map<bool, fs::path> files;
  fs::path& p = files[new_default];
  if (!p.empty()) return p;
  static const fs::path dir =
      fs::temp_directory_path() / ("dteach-bench-dataset-" + std::to_string(::getpid()));
  static const struct Cleanup {
    ~Cleanup() {
      std::error_code ec;
      fs::remove_all(dir, ec);
    }
  } cleanup;
  fs::create_directories(dir);
  p = dir / (new_default ? "new.h5" : "old.h5");
  constexpr Index kRows = 2001;
  Hdf5Writer writer(p, {.deflate_level = new_default ? 1 : 4, .shuffle = true});
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 1.0);
  Layout layout;
  layout.dof = kDof;
  layout.set_channel(Channel::tau_ext, true);
  layout.has_state = true;
  for (int k = 0; k < 200; ++k) {
    Metadata meta;
    meta.name = "sim_" + std::to_string(100000 + k);
    meta.robot = "panda";
    meta.dof = kDof;
    meta.nominal_rate_hz = 100.0;
    SampleBlock b;
    b.resize(layout, kRows);
    for (Index i = 0; i < kRows; ++i) {
      const double t = static_cast<double>(i) * 0.01;
      b.t[i] = t;
      b.state[i] = i < kRows / 2 ? 1 : 2;
      for (Index j = 0; j < kDof; ++j) {
        b[Channel::q](i, j) = 0.5 * std::sin(0.3 * t + static_cast<double>(j)) + 1e-5 * noise(rng);
        b[Channel::dq](i, j) = 0.15 * std::cos(0.3 * t + static_cast<double>(j)) + 1e-3 * noise(rng);
        b[Channel::tau_ext](i, j) = 0.05 * noise(rng);
      }
    }
    writer.begin_log(meta, layout, new_default ? kRows : 0);
    writer.append(b);
    const std::vector<Label> labels = {{LabelKind::double_tap, 2.0, 2.4, 1},
                                       {LabelKind::single_tap, 6.0, 6.1, 2},
                                       {LabelKind::push, 9.0, 10.0, 3},
                                       {LabelKind::double_tap, 15.0, 15.4, 4}};
    writer.end_log(labels);
  }
  writer.commit();
  return p;
}

/// range(1): the chunk path, as for BM_Hdf5StreamRead.
void BM_Hdf5DatasetRead(benchmark::State& state) {
  const fs::path& path = dataset_file(state.range(0) != 0);
  set_direct(state.range(1) != 0);
  const std::vector<fs::path> paths{path};
  dteach::log::SampleBlock b;
  long long samples = 0;
  for (auto _ : state) {
    for (const auto& ref : dteach::log::list_logs(paths)) {
      auto reader = dteach::log::open_log(ref);
      benchmark::DoNotOptimize(reader->header().labels.data());
      while (reader->next(b, 65536)) samples += b.rows();
    }
  }
  set_direct(true);
  state.SetItemsProcessed(samples);
  state.counters["file_MB"] = static_cast<double>(fs::file_size(path)) / 1e6;
}

BENCHMARK(BM_Hdf5DatasetRead)
    ->ArgNames({"new_default", "direct"})
    ->Args({0, 0})
    ->Args({1, 0})
    ->Args({1, 1})
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

/// range(0): block size [samples]; range(1): 1 = .csv.gz, 0 = plain .csv.
void BM_CsvStreamRead(benchmark::State& state) {
  BenchFiles& files = BenchFiles::instance();
  const fs::path& path = files.csv_file(state.range(1) != 0);
  stream_read(state, {path, "bench", dteach::log::Format::csv}, files.csv_samples(),
              static_cast<Index>(state.range(0)));
}

BENCHMARK(BM_CsvStreamRead)
    ->ArgNames({"block", "gz"})
    ->Args({4096, 0})
    ->Args({65536, 0})
    ->Args({65536, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

/// The number parser alone over the data rows of the same CSV, held in memory: every cell through
/// std::from_chars, the delimiter skipped, nothing checked or stored. No CSV reader can beat it.
void BM_CsvFromCharsLimit(benchmark::State& state) {
  BenchFiles& files = BenchFiles::instance();
  std::ifstream f(files.csv_file(false), std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string all = ss.str();
  // The data rows start after the header row, the first line not starting with '#'.
  size_t pos = 0;
  while (pos < all.size() && all[pos] == '#') pos = all.find('\n', pos) + 1;
  pos = all.find('\n', pos) + 1;
  const char* const begin = all.data() + pos;
  const char* const end = all.data() + all.size();
  for (auto _ : state) {
    double sum = 0.0;
    long long cells = 0;
    for (const char* p = begin; p < end;) {
      double v = 0.0;
      const auto res = std::from_chars(p, end, v);
      if (res.ec != std::errc()) {
        state.SkipWithError("from_chars failed");
        break;
      }
      sum += v;
      ++cells;
      p = res.ptr + 1;  // ',' or '\n'
    }
    benchmark::DoNotOptimize(sum);
    if (cells != files.csv_samples() * (1 + 3 * kDof)) {
      state.SkipWithError("unexpected cell count");
      break;
    }
  }
  state.SetItemsProcessed(state.iterations() * files.csv_samples());
  state.SetBytesProcessed(state.iterations() * files.csv_samples() * kBytesPerSample);
}

BENCHMARK(BM_CsvFromCharsLimit)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
