#pragma once
/// MCAP records (https://mcap.dev/spec): the little-endian field cursor, the records a log
/// reader needs, chunk decompression (none, lz4 frames, zstd) with the CRC check. No file I/O:
/// mcap_reader.cpp feeds bytes.
#include <cstddef>
#include <cstdint>
#include <map>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace dteach::log::detail::mcap {

inline constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

enum Opcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kStatistics = 0x0B,
  kDataEnd = 0x0F,
};

/// A record whose content does not parse: `what`, and the offset of the field (in the record
/// content) where.
class RecordError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Reads little-endian fields from a record's content; RecordError when one runs past the end.
class Cursor {
 public:
  explicit Cursor(std::span<const std::uint8_t> bytes) : b_(bytes) {}
  std::uint8_t u8();
  std::uint16_t u16();
  std::uint32_t u32();
  std::uint64_t u64();
  std::string_view string();               ///< u32 length + bytes
  std::span<const std::uint8_t> bytes32();  ///< u32 length + bytes
  std::span<const std::uint8_t> bytes64();  ///< u64 length + bytes
  std::span<const std::uint8_t> rest();
  /// A map<K, u64>'s entries (u32 byte length, then key/value pairs).
  std::map<std::uint16_t, std::uint64_t> u16_u64_map();
  void skip_string_map();  ///< map<string, string>
  [[nodiscard]] std::size_t pos() const noexcept { return pos_; }

 private:
  std::span<const std::uint8_t> take(std::size_t n, const char* what);
  std::span<const std::uint8_t> b_;
  std::size_t pos_ = 0;
};

struct Schema {
  std::uint16_t id = 0;
  std::string name;
  std::string encoding;
  std::string data;
};
struct Channel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;
  std::string topic;
  std::string message_encoding;
};
struct MessageView {
  std::uint16_t channel_id = 0;
  std::uint64_t log_time = 0;  ///< [ns]
  std::span<const std::uint8_t> data;
};
struct ChunkHeader {
  std::uint64_t start_time = 0;
  std::uint64_t end_time = 0;
  std::uint64_t uncompressed_size = 0;
  std::uint32_t uncompressed_crc = 0;  ///< 0 = not computed
  std::string compression;
  std::span<const std::uint8_t> records;  ///< compressed
};
struct ChunkIndex {
  std::uint64_t start_time = 0;
  std::uint64_t chunk_offset = 0;
  std::uint64_t chunk_length = 0;
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;  ///< channels in the chunk
};
struct Footer {
  std::uint64_t summary_start = 0;  ///< 0 = no summary section
};

Schema parse_schema(std::span<const std::uint8_t> content);
Channel parse_channel(std::span<const std::uint8_t> content);
MessageView parse_message(std::span<const std::uint8_t> content);
/// `partial`: the record was cut by the end of the file; `records` is what there is of them.
ChunkHeader parse_chunk(std::span<const std::uint8_t> content, bool partial = false);
ChunkIndex parse_chunk_index(std::span<const std::uint8_t> content);
Footer parse_footer(std::span<const std::uint8_t> content);
/// Statistics: channel id -> message count.
std::map<std::uint16_t, std::uint64_t> parse_statistics_counts(std::span<const std::uint8_t> content);

/// The largest chunk the reader decompresses [bytes]: a larger uncompressed_size is refused as
/// corrupt rather than allocated. Recorders write chunks of a few MB (rosbag2: 768 KiB..4 MiB).
inline constexpr std::uint64_t kMaxChunkBytes = std::uint64_t{256} << 20;

/// Decompresses `chunk.records` into `out` (resized to uncompressed_size) and checks the CRC
/// when one is given. RecordError for an unknown compression, a corrupt stream, a size or CRC
/// mismatch. With `partial` (the chunk record was cut by the end of the file) a prefix is
/// decompressed as far as the bytes allow, without size or CRC checks.
void decompress(const ChunkHeader& chunk, std::vector<std::uint8_t>& out, bool partial = false);

/// A record inside a byte range (a chunk's records, or a file buffer).
struct RecordView {
  std::uint8_t opcode = 0;
  std::span<const std::uint8_t> content;
  std::size_t offset = 0;  ///< of the opcode byte, in the range
};
/// Steps through the records of a range; next() returns false at its end or at an incomplete
/// record (truncated() then says so).
class RecordIterator {
 public:
  explicit RecordIterator(std::span<const std::uint8_t> range) : r_(range) {}
  bool next(RecordView& out);
  [[nodiscard]] bool truncated() const noexcept { return truncated_; }
  [[nodiscard]] std::size_t pos() const noexcept { return pos_; }

 private:
  std::span<const std::uint8_t> r_;
  std::size_t pos_ = 0;
  bool truncated_ = false;
};

[[nodiscard]] std::uint32_t crc32(std::span<const std::uint8_t> bytes) noexcept;

}  // namespace dteach::log::detail::mcap
