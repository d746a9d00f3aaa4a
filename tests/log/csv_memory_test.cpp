// Reading a CSV log takes memory bounded by the block size, not by the file: a generated file of
// a few hundred MB is read in blocks while the process's peak resident set (VmHWM) is watched.
// Its own binary, so no other test's allocations are in the high-water mark.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <numbers>
#include <string>

#include "dteach/log/io.hpp"

namespace dteach::log {
namespace {

namespace fs = std::filesystem;

/// A /proc/self/status field in bytes (VmRSS, VmHWM); -1 when unavailable.
long long status_bytes(const std::string& key) {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind(key + ":", 0) == 0) return std::atoll(line.c_str() + key.size() + 1) * 1024;
  }
  return -1;
}

/// Resets VmHWM to the current RSS (Linux >= 4.0); false when the kernel refuses.
bool reset_peak() {
  std::ofstream f("/proc/self/clear_refs");
  f << "5";
  f.flush();
  return static_cast<bool>(f);
}

constexpr int kDof = 7;
constexpr Index kRows = 700'000;  // 23 cells of full-length digits a row: about 310 MB of CSV
constexpr Index kBlockRows = 65536;

class CsvMemoryTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("dteach_csv_memory_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(CsvMemoryTest, ReadingAFewHundredMegabytesStaysWithinAFewBlocks) {
  // Linux (the platform dteach targets) has both since 4.0: without them the bound is unmeasured,
  // which is a failure, not a pass.
  ASSERT_GE(status_bytes("VmHWM"), 0) << "/proc/self/status has no VmHWM";
  ASSERT_TRUE(reset_peak()) << "/proc/self/clear_refs refused '5' (peak RSS reset)";

  Metadata meta;
  meta.name = "big";
  meta.dof = kDof;
  meta.nominal_rate_hz = 1000.0;
  Layout layout;
  layout.dof = kDof;
  layout.set_channel(Channel::tau_ext, true);
  layout.has_state = true;
  const fs::path p = dir_ / "big.csv";
  {
    // Written block by block (the writer is streaming too), values with full-length digits.
    CsvWriter writer(p, meta, layout);
    SampleBlock b;
    for (Index first = 0; first < kRows; first += kBlockRows) {
      const Index n = std::min(kBlockRows, kRows - first);
      b.resize(layout, n);
      for (Index i = 0; i < n; ++i) {
        const double t = static_cast<double>(first + i) * 1e-3;
        b.t[i] = t;
        for (Index j = 0; j < kDof; ++j) {
          const double w = 0.7 + 0.1 * static_cast<double>(j);
          b[Channel::q](i, j) = std::sin(w * t);
          b[Channel::dq](i, j) = w * std::cos(w * t);
          b[Channel::tau_ext](i, j) = 0.01 * std::sin(13.0 * w * t);
        }
        b.state[i] = static_cast<int>((first + i) / 5000 % 3);
      }
      writer.append(b);
    }
    writer.commit({});
  }
  const auto file_bytes = static_cast<long long>(fs::file_size(p));
  ASSERT_GT(file_bytes, 200'000'000);

  // The decoded block and the reader's text buffer (one chunk plus one line, 2 MiB) are what
  // reading needs; the allowance is three blocks plus 16 MiB for the allocator and zlib. Holding
  // the file, or its parsed samples (kRows x 22 doubles, 123 MB), would be far beyond it.
  const long long block_bytes = kBlockRows * (1 + 3 * kDof) * 8 + kBlockRows * 4;
  const long long allowance = 3 * block_bytes + (16LL << 20);
  ASSERT_LT(allowance, file_bytes / 4);  // the bound could fail

  for (Index block_rows : {Index{4096}, kBlockRows}) {
    SCOPED_TRACE(block_rows);
    ASSERT_TRUE(reset_peak());
    const long long base = status_bytes("VmRSS");
    Index rows = 0;
    double checksum = 0.0;
    {
      auto reader = open_log({p, "big", Format::csv});
      ASSERT_EQ(reader->header().samples, kRows);
      SampleBlock b;
      while (reader->next(b, block_rows)) {
        rows += b.rows();
        checksum += b[Channel::tau_ext](b.rows() - 1, kDof - 1);
      }
    }
    const long long peak = status_bytes("VmHWM") - base;
    EXPECT_EQ(rows, kRows);
    EXPECT_TRUE(std::isfinite(checksum));
    EXPECT_LT(peak, allowance) << "file " << file_bytes / 1000000 << " MB, peak above baseline "
                               << peak / 1000000 << " MB, allowed " << allowance / 1000000 << " MB";
    std::printf("block %lld rows: peak %.1f MB above baseline for a %.0f MB file (allowed %.1f MB)\n",
                static_cast<long long>(block_rows), static_cast<double>(peak) / 1e6,
                static_cast<double>(file_bytes) / 1e6, static_cast<double>(allowance) / 1e6);
  }
}

}  // namespace
}  // namespace dteach::log
