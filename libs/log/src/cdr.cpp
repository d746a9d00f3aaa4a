// CDR payload reading (cdr.hpp): alignment is relative to the byte after the encapsulation
// header, as every ROS 2 middleware writes it.
#include "cdr.hpp"

#include <bit>
#include <cstdio>
#include <cstring>

namespace dteach::log::detail::cdr {

namespace {
std::uint32_t swap32(std::uint32_t v) noexcept {
  return (v >> 24) | ((v >> 8) & 0xff00u) | ((v << 8) & 0xff0000u) | (v << 24);
}
std::uint64_t swap64(std::uint64_t v) noexcept {
  return (static_cast<std::uint64_t>(swap32(static_cast<std::uint32_t>(v))) << 32) |
         swap32(static_cast<std::uint32_t>(v >> 32));
}
constexpr bool kHostLittle = std::endian::native == std::endian::little;
}  // namespace

Reader::Reader(std::span<const std::uint8_t> message) : data_(message) {
  if (data_.size() < 4) {
    throw CdrError("message of " + std::to_string(data_.size()) +
                       " bytes is shorter than the 4-byte CDR encapsulation header",
                   0);
  }
  if (data_[0] != 0 || data_[1] > 1) {
    char kind[16];
    std::snprintf(kind, sizeof kind, "0x%02x%02x", data_[0], data_[1]);
    throw CdrError(std::string("CDR encapsulation kind ") + kind +
                       " is not plain CDR (0x0000 big endian or 0x0001 little endian)",
                   0);
  }
  little_ = data_[1] == 1;
}

void Reader::need(std::size_t bytes, const char* what) const {
  if (bytes > data_.size() - pos_) {
    throw CdrError(std::string("message ends inside ") + what + " (" + std::to_string(bytes) +
                       " bytes needed, " + std::to_string(data_.size() - pos_) + " left)",
                   pos_);
  }
}

void Reader::align(std::size_t size) {
  const std::size_t rel = (pos_ - 4) % size;
  if (rel == 0) return;
  const std::size_t pad = size - rel;
  need(pad, "alignment padding");
  pos_ += pad;
}

std::uint8_t Reader::u8() {
  need(1, "a byte");
  return data_[pos_++];
}

std::uint32_t Reader::u32() {
  align(4);
  need(4, "a 32-bit integer");
  std::uint32_t v = 0;
  std::memcpy(&v, data_.data() + pos_, 4);
  pos_ += 4;
  return little_ == kHostLittle ? v : swap32(v);
}

double Reader::f64() {
  align(8);
  need(8, "a float64");
  std::uint64_t v = 0;
  std::memcpy(&v, data_.data() + pos_, 8);
  pos_ += 8;
  if (little_ != kHostLittle) v = swap64(v);
  return std::bit_cast<double>(v);
}

std::string_view Reader::string() {
  align(4);
  const std::size_t at = pos_;
  const std::uint32_t n = u32();
  if (n == 0) throw CdrError("string length 0 (a CDR string holds at least its NUL)", at);
  need(n, "a string");
  const char* p = reinterpret_cast<const char*>(data_.data() + pos_);
  if (p[n - 1] != '\0') throw CdrError("string is not NUL-terminated", at);
  pos_ += n;
  return {p, n - 1};
}

std::uint32_t Reader::sequence_length(std::size_t element_size) {
  align(4);
  const std::size_t at = pos_;
  const std::uint32_t n = u32();
  // Each element takes at least element_size bytes: a length beyond what is left is corrupt,
  // and refusing it here keeps a hostile length from sizing an allocation.
  if (element_size > 0 && n > (data_.size() - pos_) / element_size) {
    throw CdrError("sequence length " + std::to_string(n) + " exceeds the " +
                       std::to_string(data_.size() - pos_) + " bytes left",
                   at);
  }
  return n;
}

void Reader::f64_array(std::span<double> out) {
  if (out.empty()) return;
  align(8);
  need(8 * out.size(), "a float64 array");
  std::memcpy(out.data(), data_.data() + pos_, 8 * out.size());
  pos_ += 8 * out.size();
  if (little_ != kHostLittle) {
    for (double& d : out) d = std::bit_cast<double>(swap64(std::bit_cast<std::uint64_t>(d)));
  }
}

void Reader::skip_f64(std::size_t n) {
  if (n == 0) return;
  align(8);
  need(8 * n, "a float64 array");
  pos_ += 8 * n;
}

}  // namespace dteach::log::detail::cdr
