// Shared fixtures of the CSV tests (csv_reader_test, csv_header_test, csv_labels_test,
// csv_writer_test): a temporary directory per test with read and error-message helpers, a
// bit-exact matrix comparison and a log with distinct values in every cell. Test-only; inline
// so each test uses what it needs.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <sstream>
#include <string>

#include "dteach/core/error.hpp"
#include "dteach/log/io.hpp"

namespace dteach::log::csv_fixture {

namespace fs = std::filesystem;

class CsvTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("dteach_csv_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path write(const std::string& name, const std::string& text) const {
    const fs::path p = dir_ / name;
    std::ofstream f(p, std::ios::binary);
    f << text;
    return p;
  }
  static std::string slurp(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    std::stringstream s;
    s << f.rdbuf();
    return s.str();
  }
  static LogRef ref(const fs::path& p) {
    const bool gz = p.extension() == ".gz";  // run.csv.gz is the log 'run'
    return {p, gz ? p.stem().stem().string() : p.stem().string(), Format::csv};
  }
  /// NaN/Inf values the reader counted once it has read the whole log (the count is "so far").
  static long long non_finite_after_reading(const fs::path& p) {
    auto reader = open_log(ref(p), ReadOptions{.allow_nan = true});
    SampleBlock b;
    while (reader->next(b, 2)) {
    }
    return reader->non_finite_count();
  }
  static JointLog read(const fs::path& p, bool allow_nan = false) {
    return read_log(ref(p), ReadOptions{.allow_nan = allow_nan});
  }
  size_t entries() const {
    return static_cast<size_t>(
        std::distance(fs::directory_iterator(dir_), fs::directory_iterator()));
  }

  /// Writes `name` with `text`, reads it and expects an InputError naming the file and every
  /// fragment.
  void expect_error(const std::string& name, const std::string& text,
                    std::initializer_list<std::string> fragments, bool allow_nan = false) {
    expect_read_error(write(name, text), fragments, allow_nan);
  }
  static void expect_read_error(const fs::path& p, std::initializer_list<std::string> fragments,
                                bool allow_nan = false) {
    expect_message(p, p.filename().string(), fragments, allow_nan);
  }
  /// Errors in the sidecar name the sidecar, not the log.
  static void expect_labels_error(const fs::path& p, std::initializer_list<std::string> fragments) {
    expect_message(p, csv_labels_path(p).filename().string(), fragments, false);
  }
  static void expect_message(const fs::path& p, const std::string& file_name,
                             std::initializer_list<std::string> fragments, bool allow_nan) {
    try {
      (void)read(p, allow_nan);
      ADD_FAILURE() << "no InputError for " << p;
    } catch (const InputError& e) {
      const std::string msg = e.what();
      EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
      EXPECT_NE(msg.find("file '"), std::string::npos) << msg;
      EXPECT_NE(msg.find(file_name + "'"), std::string::npos) << msg;
      for (const auto& f : fragments) {
        EXPECT_NE(msg.find(f), std::string::npos) << "'" << f << "' not in: " << msg;
      }
    }
  }

  fs::path dir_;
};

template <class M>
inline void expect_same_bits(const M& a, const M& b, const char* what) {
  ASSERT_EQ(a.rows(), b.rows()) << what;
  ASSERT_EQ(a.cols(), b.cols()) << what;
  ASSERT_EQ(std::memcmp(a.data(), b.data(), static_cast<size_t>(a.size()) * sizeof(double)), 0)
      << what;
}

inline JointLog make_log(int dof, Index n, bool with_state = true) {
  JointLog log;
  log.meta.name = "run";
  log.meta.robot = "panda";
  log.meta.dof = dof;
  log.meta.nominal_rate_hz = 1000.0;
  log.meta.source = "csv_test";
  log.layout.dof = dof;
  log.layout.set_channel(Channel::tau_J, true);
  log.layout.set_channel(Channel::tau_ext, true);
  log.layout.has_state = with_state;
  log.samples.resize(log.layout, n);
  for (Index i = 0; i < n; ++i) {
    log.samples.t[i] = 0.001 * static_cast<double>(i);
    for (Channel c : kAllChannels) {
      if (!log.layout.has_channel(c)) continue;
      for (int j = 0; j < dof; ++j) {
        log.samples[c](i, j) =
            static_cast<double>(static_cast<int>(c) * 100 + j) + 0.5 * static_cast<double>(i);
      }
    }
    if (with_state) log.samples.state[i] = static_cast<int>(i % kBehaviorStateCount);
  }
  return log;
}

/// A header row of 2 joints, q, dq and tau_J (line 1 of the malformed logs).
inline const std::string kHeader = "t,q1,q2,dq1,dq2,tau_J1,tau_J2\n";  // line 1

}  // namespace dteach::log::csv_fixture
