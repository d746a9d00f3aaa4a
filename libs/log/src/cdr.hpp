#pragma once
/// A reader of ROS 2 CDR (OMG XCDR1, plain CDR) message payloads: the 4-byte encapsulation header
/// (0x00 0x00 big endian, 0x00 0x01 little endian), then primitives aligned to their size relative
/// to the payload start. Only what the ROS message decoders need (ros_messages.hpp).
#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>

namespace dteach::log::detail::cdr {

/// A payload that cannot be decoded: `what` and the byte offset (from the message start) where.
class CdrError : public std::runtime_error {
 public:
  CdrError(const std::string& what, std::size_t offset)
      : std::runtime_error(what), offset_(offset) {}
  [[nodiscard]] std::size_t offset() const noexcept { return offset_; }

 private:
  std::size_t offset_;
};

class Reader {
 public:
  /// Reads the encapsulation header; CdrError for a short buffer or an encapsulation other than
  /// plain CDR (parameter-list and XCDR2 kinds are not what rosbag2 records).
  explicit Reader(std::span<const std::uint8_t> message);

  [[nodiscard]] bool little_endian() const noexcept { return little_; }
  [[nodiscard]] std::size_t offset() const noexcept { return pos_; }  ///< from the message start
  [[nodiscard]] std::size_t remaining() const noexcept { return data_.size() - pos_; }

  std::uint8_t u8();
  std::uint32_t u32();
  std::int32_t i32() { return static_cast<std::int32_t>(u32()); }
  double f64();
  /// A CDR string: u32 length including the terminating NUL, the bytes, the NUL.
  std::string_view string();
  /// A sequence length (u32), checked against the bytes left for elements of `element_size`.
  std::uint32_t sequence_length(std::size_t element_size);
  /// `out.size()` consecutive float64 (a fixed array, or a sequence after its length).
  void f64_array(std::span<double> out);
  /// Skips `n` float64 (aligned).
  void skip_f64(std::size_t n);

 private:
  void align(std::size_t size);
  void need(std::size_t bytes, const char* what) const;

  std::span<const std::uint8_t> data_;
  std::size_t pos_ = 4;
  bool little_ = true;
};

}  // namespace dteach::log::detail::cdr
