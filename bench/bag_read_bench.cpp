// Read rate of a ROS 2 bag (MCAP, zstd chunks of 4 MB, FrankaState at 1 kHz) through
// LogReader::next: chunk decompression, CDR decoding and the sample checks together.
//
// The bag is DTEACH_BENCH_BAG when set, else one of DTEACH_BENCH_BAG_MB megabytes (default 2048)
// written once into a temporary directory by tests/log/rosbag/make_bags.mjs (node and
// scripts/npm/node_modules needed) and removed at exit. Bytes/s counts the bag's bytes on disk,
// items/s samples.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "dteach/log/io.hpp"

namespace {

namespace fs = std::filesystem;

struct Bag {
  fs::path file;
  fs::path dir;  ///< removed at exit when the bag was generated here
  ~Bag() {
    std::error_code ec;
    if (!dir.empty()) fs::remove_all(dir, ec);
  }
};

const Bag& bag() {
  static const Bag b = [] {
    Bag out;
    if (const char* given = std::getenv("DTEACH_BENCH_BAG"); given && *given) {
      out.file = given;
      return out;
    }
    const char* mb = std::getenv("DTEACH_BENCH_BAG_MB");
    out.dir = fs::temp_directory_path() / ("dteach-bag-bench-" + std::to_string(getpid()));
    fs::create_directories(out.dir);
    out.file = out.dir / "bench.mcap";
    const std::string cmd = "node '" DTEACH_SOURCE_DIR "/tests/log/rosbag/make_bags.mjs' large '" +
                            out.file.string() + "' " + (mb && *mb ? mb : "2048") + " > /dev/null";
    if (std::system(cmd.c_str()) != 0) {
      std::fprintf(stderr, "bag_read_bench: '%s' failed\n", cmd.c_str());
      std::exit(1);
    }
    return out;
  }();
  return b;
}

void BM_BagRead(benchmark::State& state) {
  const fs::path paths[] = {bag().file};
  const auto refs = dteach::log::list_logs(paths);
  dteach::log::ReadOptions options;
  long long samples = 0;
  for (auto _ : state) {
    auto reader = dteach::log::open_log(refs.front(), options);
    dteach::log::SampleBlock block;
    while (reader->next(block, state.range(0))) samples += block.rows();
    benchmark::DoNotOptimize(block.t.data());
  }
  state.SetItemsProcessed(samples);
  state.SetBytesProcessed(static_cast<std::int64_t>(fs::file_size(bag().file)) *
                          static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_BagRead)->Arg(4096)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
