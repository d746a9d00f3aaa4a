// MCAP record parsing and chunk decompression (mcap_records.hpp).
#include "mcap_records.hpp"

#include <lz4frame.h>
#include <zlib.h>
#include <zstd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <memory>

namespace dteach::log::detail::mcap {

std::span<const std::uint8_t> Cursor::take(std::size_t n, const char* what) {
  if (n > b_.size() - pos_) {
    throw RecordError(std::string("the record ends inside its ") + what + " (at byte " +
                      std::to_string(pos_) + " of " + std::to_string(b_.size()) +
                      ", " + std::to_string(n) + " bytes needed)");
  }
  const auto s = b_.subspan(pos_, n);
  pos_ += n;
  return s;
}

namespace {
template <typename T>
T little(std::span<const std::uint8_t> s) {
  T v = 0;
  for (std::size_t i = 0; i < sizeof(T); ++i) v |= static_cast<T>(static_cast<T>(s[i]) << (8 * i));
  return v;
}
}  // namespace

std::uint8_t Cursor::u8() { return take(1, "u8 field")[0]; }
std::uint16_t Cursor::u16() { return little<std::uint16_t>(take(2, "u16 field")); }
std::uint32_t Cursor::u32() { return little<std::uint32_t>(take(4, "u32 field")); }
std::uint64_t Cursor::u64() { return little<std::uint64_t>(take(8, "u64 field")); }
std::string_view Cursor::string() {
  const std::uint32_t n = u32();
  const auto s = take(n, "string");
  return {reinterpret_cast<const char*>(s.data()), s.size()};
}
std::span<const std::uint8_t> Cursor::bytes32() { return take(u32(), "byte array"); }
std::span<const std::uint8_t> Cursor::bytes64() {
  const std::uint64_t n = u64();
  if (n > b_.size() - pos_) take(b_.size() - pos_ + 1, "byte array");  // throws
  return take(static_cast<std::size_t>(n), "byte array");
}
std::span<const std::uint8_t> Cursor::rest() { return take(b_.size() - pos_, "data"); }

std::map<std::uint16_t, std::uint64_t> Cursor::u16_u64_map() {
  Cursor m(take(u32(), "map"));
  std::map<std::uint16_t, std::uint64_t> out;
  while (m.pos() < m.b_.size()) {
    const std::uint16_t k = m.u16();
    out[k] = m.u64();
  }
  return out;
}

void Cursor::skip_string_map() {
  (void)take(u32(), "map");
}

Schema parse_schema(std::span<const std::uint8_t> content) {
  Cursor c(content);
  Schema s;
  s.id = c.u16();
  s.name = std::string(c.string());
  s.encoding = std::string(c.string());
  const auto d = c.bytes32();
  s.data.assign(reinterpret_cast<const char*>(d.data()), d.size());
  return s;
}

Channel parse_channel(std::span<const std::uint8_t> content) {
  Cursor c(content);
  Channel ch;
  ch.id = c.u16();
  ch.schema_id = c.u16();
  ch.topic = std::string(c.string());
  ch.message_encoding = std::string(c.string());
  c.skip_string_map();
  return ch;
}

MessageView parse_message(std::span<const std::uint8_t> content) {
  Cursor c(content);
  MessageView m;
  m.channel_id = c.u16();
  (void)c.u32();  // sequence
  m.log_time = c.u64();
  (void)c.u64();  // publish_time
  m.data = c.rest();
  return m;
}

ChunkHeader parse_chunk(std::span<const std::uint8_t> content, bool partial) {
  Cursor c(content);
  ChunkHeader h;
  h.start_time = c.u64();
  h.end_time = c.u64();
  h.uncompressed_size = c.u64();
  h.uncompressed_crc = c.u32();
  h.compression = std::string(c.string());
  if (partial) {
    (void)c.u64();
    h.records = c.rest();
  } else {
    h.records = c.bytes64();
  }
  return h;
}

ChunkIndex parse_chunk_index(std::span<const std::uint8_t> content) {
  Cursor c(content);
  ChunkIndex x;
  x.start_time = c.u64();
  (void)c.u64();  // message_end_time
  x.chunk_offset = c.u64();
  x.chunk_length = c.u64();
  x.message_index_offsets = c.u16_u64_map();
  return x;
}

Footer parse_footer(std::span<const std::uint8_t> content) {
  Cursor c(content);
  Footer f;
  f.summary_start = c.u64();
  (void)c.u64();  // summary_offset_start
  (void)c.u32();  // summary_crc
  return f;
}

std::map<std::uint16_t, std::uint64_t> parse_statistics_counts(std::span<const std::uint8_t> content) {
  Cursor c(content);
  (void)c.u64();  // message_count
  (void)c.u16();  // schema_count
  for (int i = 0; i < 4; ++i) (void)c.u32();  // channel, attachment, metadata, chunk counts
  (void)c.u64();
  (void)c.u64();
  return c.u16_u64_map();
}

std::uint32_t crc32(std::span<const std::uint8_t> bytes) noexcept {
  uLong crc = ::crc32(0L, Z_NULL, 0);
  std::size_t done = 0;
  while (done < bytes.size()) {
    const auto n = static_cast<uInt>(std::min<std::size_t>(bytes.size() - done, 1u << 30));
    crc = ::crc32(crc, bytes.data() + done, n);
    done += n;
  }
  return static_cast<std::uint32_t>(crc);
}

namespace {

void lz4_decompress(std::span<const std::uint8_t> in, std::vector<std::uint8_t>& out, bool partial) {
  LZ4F_dctx* raw = nullptr;
  if (LZ4F_isError(LZ4F_createDecompressionContext(&raw, LZ4F_VERSION))) {
    throw RecordError("cannot create an lz4 decompression context");
  }
  const std::unique_ptr<LZ4F_dctx, decltype(&LZ4F_freeDecompressionContext)> ctx(
      raw, LZ4F_freeDecompressionContext);
  std::size_t in_pos = 0;
  std::size_t out_pos = 0;
  while (in_pos < in.size()) {
    std::size_t dst = out.size() - out_pos;
    std::size_t src = in.size() - in_pos;
    const std::size_t r = LZ4F_decompress(ctx.get(), out.data() + out_pos, &dst, in.data() + in_pos,
                                          &src, nullptr);
    if (LZ4F_isError(r)) {
      if (partial) break;
      throw RecordError(std::string("lz4 chunk data is corrupt (") + LZ4F_getErrorName(r) + ")");
    }
    in_pos += src;
    out_pos += dst;
    if (r == 0) break;  // frame complete
    if (src == 0 && dst == 0) {
      if (partial) break;
      throw RecordError("lz4 chunk data decompresses to more than its uncompressed_size " +
                        std::to_string(out.size()));
    }
  }
  if (partial) {
    out.resize(out_pos);
  } else if (out_pos != out.size()) {
    throw RecordError("lz4 chunk data decompresses to " + std::to_string(out_pos) +
                      " bytes, the chunk says uncompressed_size " + std::to_string(out.size()));
  }
}

void zstd_decompress(std::span<const std::uint8_t> in, std::vector<std::uint8_t>& out, bool partial) {
  const std::unique_ptr<ZSTD_DStream, decltype(&ZSTD_freeDStream)> ds(ZSTD_createDStream(),
                                                                     ZSTD_freeDStream);
  if (!ds) throw RecordError("cannot create a zstd decompression context");
  ZSTD_inBuffer ib{in.data(), in.size(), 0};
  ZSTD_outBuffer ob{out.data(), out.size(), 0};
  while (true) {
    const std::size_t r = ZSTD_decompressStream(ds.get(), &ob, &ib);
    if (ZSTD_isError(r)) {
      if (partial) break;
      throw RecordError(std::string("zstd chunk data is corrupt (") + ZSTD_getErrorName(r) + ")");
    }
    if (r == 0 && ib.pos == ib.size) break;        // frame(s) complete
    if (ib.pos == ib.size && ob.pos < ob.size) {  // input used up mid-frame
      if (partial) break;
      throw RecordError("zstd chunk data ends inside its frame");
    }
    if (ob.pos == ob.size) {
      if (r == 0 || partial) break;
      // Output full but the frame goes on: more data than uncompressed_size says.
      std::uint8_t extra = 0;
      ZSTD_outBuffer probe{&extra, 1, 0};
      const std::size_t r2 = ZSTD_decompressStream(ds.get(), &probe, &ib);
      if (!ZSTD_isError(r2) && probe.pos == 0 && r2 == 0) break;
      throw RecordError("zstd chunk data decompresses to more than its uncompressed_size " +
                        std::to_string(out.size()));
    }
  }
  if (partial) {
    out.resize(ob.pos);
  } else if (ob.pos != out.size()) {
    throw RecordError("zstd chunk data decompresses to " + std::to_string(ob.pos) +
                      " bytes, the chunk says uncompressed_size " + std::to_string(out.size()));
  }
}

}  // namespace

void decompress(const ChunkHeader& chunk, std::vector<std::uint8_t>& out, bool partial) {
  if (chunk.uncompressed_size > kMaxChunkBytes) {
    throw RecordError("chunk uncompressed_size " + std::to_string(chunk.uncompressed_size) +
                      " exceeds the reader's limit of " + std::to_string(kMaxChunkBytes) + " bytes");
  }
  const auto size = static_cast<std::size_t>(chunk.uncompressed_size);
  if (chunk.compression.empty()) {
    const std::size_t n = partial ? std::min(size, chunk.records.size()) : size;
    if (!partial && chunk.records.size() != size) {
      throw RecordError("uncompressed chunk holds " + std::to_string(chunk.records.size()) +
                        " bytes, its uncompressed_size says " + std::to_string(size));
    }
    out.assign(chunk.records.begin(), chunk.records.begin() + static_cast<std::ptrdiff_t>(n));
  } else {
    out.resize(size);
    if (chunk.compression == "lz4") {
      lz4_decompress(chunk.records, out, partial);
    } else if (chunk.compression == "zstd") {
      zstd_decompress(chunk.records, out, partial);
    } else {
      std::string shown;
      for (char ch : chunk.compression.substr(0, 32)) {
        shown += (ch >= 0x20 && ch < 0x7f) ? ch : '?';
      }
      throw RecordError("unknown chunk compression '" + shown +
                        "' (expected none, lz4 or zstd)");
    }
  }
  if (!partial && chunk.uncompressed_crc != 0) {
    const std::uint32_t got = crc32(out);
    if (got != chunk.uncompressed_crc) {
      char buf[96];
      std::snprintf(buf, sizeof buf, "chunk CRC mismatch: the records' CRC-32 is 0x%08x, the chunk says 0x%08x",
                    got, chunk.uncompressed_crc);
      throw RecordError(buf);
    }
  }
}

bool RecordIterator::next(RecordView& out) {
  if (pos_ >= r_.size()) return false;
  if (r_.size() - pos_ < 9) {
    truncated_ = true;
    return false;
  }
  const std::uint8_t op = r_[pos_];
  std::uint64_t len = 0;
  for (int i = 0; i < 8; ++i) len |= static_cast<std::uint64_t>(r_[pos_ + 1 + static_cast<std::size_t>(i)]) << (8 * i);
  if (len > r_.size() - pos_ - 9) {
    truncated_ = true;
    return false;
  }
  out.opcode = op;
  out.offset = pos_;
  out.content = r_.subspan(pos_ + 9, static_cast<std::size_t>(len));
  pos_ += 9 + static_cast<std::size_t>(len);
  return true;
}

}  // namespace dteach::log::detail::mcap
