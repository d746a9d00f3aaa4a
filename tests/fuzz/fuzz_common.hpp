#pragma once
// Shared by every harness: the contract a fuzzed input must meet. A dteach::Error (the documented
// one-line refusal) is a correct answer to a malformed input; any other exception is the
// "internal error" the CLI reserves for bugs, so it escapes the harness and libFuzzer (or the
// replay driver) reports it with the input that caused it. Crashes, leaks and undefined
// behaviour are reported by the sanitizers.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "dteach/core/error.hpp"

namespace dteach::fuzz {

/// Runs `f`; a dteach::Error is an accepted outcome, anything else propagates.
template <class F>
void expect_documented_errors_only(F&& f) {
  try {
    f();
  } catch (const dteach::Error& e) {
    const std::string_view msg = e.what();
    // The documented error is one line: a raw newline would break "file: row: what" parsing.
    if (msg.find('\n') != std::string_view::npos) {
      std::fprintf(stderr, "dteach::Error message spans lines: %s\n", e.what());
      std::abort();
    }
  }
}

/// A private scratch file, reused across runs of one process (readers take paths, not bytes).
class ScratchFile {
 public:
  explicit ScratchFile(const std::string& name) {
    dir_ = std::filesystem::temp_directory_path() /
           ("dteach-fuzz-" + std::to_string(static_cast<long>(::getpid())));
    std::filesystem::create_directories(dir_);
    path_ = dir_ / name;
  }
  ScratchFile(const ScratchFile&) = delete;
  ScratchFile& operator=(const ScratchFile&) = delete;
  ~ScratchFile() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  /// Replaces the file's content with `size` bytes at `data`; returns its path.
  const std::filesystem::path& write(const std::uint8_t* data, std::size_t size) const {
    write_to(path_, data, size);
    return path_;
  }
  /// Another file in the same directory (e.g. a sidecar).
  [[nodiscard]] std::filesystem::path sibling(const std::string& name) const { return dir_ / name; }
  static void write_to(const std::filesystem::path& p, const std::uint8_t* data, std::size_t size) {
    std::ofstream out(p, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }

 private:
  std::filesystem::path dir_;
  std::filesystem::path path_;
};

/// Reads doubles, ints and bytes off the front of a fuzz input; 0 once it is used up.
class Bytes {
 public:
  Bytes(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  [[nodiscard]] bool empty() const noexcept { return pos_ >= size_; }
  std::uint8_t byte() noexcept { return pos_ < size_ ? data_[pos_++] : 0; }
  double real() noexcept {
    std::uint64_t bits = 0;
    for (int i = 0; i < 8; ++i) bits |= static_cast<std::uint64_t>(byte()) << (8 * i);
    double d = 0.0;
    static_assert(sizeof d == sizeof bits);
    __builtin_memcpy(&d, &bits, sizeof d);
    return d;
  }
  /// A double in a physically plausible range most of the time, anything now and then: pure
  /// random bits are almost never near the recognizer's thresholds.
  double value(double scale) noexcept {
    const std::uint8_t mode = byte();
    if (mode < 200) return (static_cast<double>(byte()) - 128.0) / 128.0 * scale;
    if (mode < 250) return static_cast<double>(static_cast<std::int8_t>(byte())) * scale * 10.0;
    return real();
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

}  // namespace dteach::fuzz
