// MCAP records (libs/log/src/mcap_records): files written by @mcap/core's McapWriter
// (tests/log/rosbag/make_bags.mjs) walked record by record, chunks decompressed (none, lz4, zstd)
// and their CRCs checked. Expected counts come from how make_bags.mjs builds the session: 4001
// samples (40 s at 100 Hz), each a JointState and a FrankaState message, and a /rosout message
// every 500 samples (9): 8011 messages.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <vector>

#include "mcap_records.hpp"

namespace {

namespace fs = std::filesystem;
using namespace dteach::log::detail::mcap;

fs::path fixtures() {
  const char* dir = std::getenv("DTEACH_ROSBAG_FIXTURES");
  return dir ? fs::path(dir) : fs::path();
}

std::vector<std::uint8_t> file_bytes(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  EXPECT_TRUE(f.good()) << p;
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

struct Walk {
  std::map<std::string, int> compressions;
  long long messages = 0;
  int chunks = 0;
  int chunk_indexes = 0;
  bool footer = false;
};

Walk walk(const std::vector<std::uint8_t>& file) {
  Walk w;
  EXPECT_TRUE(std::equal(kMagic, kMagic + 8, file.begin()));
  RecordIterator it(std::span<const std::uint8_t>(file).subspan(8));
  RecordView r;
  std::vector<std::uint8_t> chunk;
  while (it.next(r)) {
    if (r.opcode == kFooter) w.footer = true;
    if (r.opcode == kChunkIndex) ++w.chunk_indexes;
    if (r.opcode == kMessage) ++w.messages;
    if (r.opcode != kChunk) continue;
    ++w.chunks;
    const ChunkHeader h = parse_chunk(r.content);
    ++w.compressions[h.compression];
    decompress(h, chunk);
    EXPECT_EQ(chunk.size(), h.uncompressed_size);
    RecordIterator in(chunk);
    RecordView m;
    while (in.next(m)) w.messages += m.opcode == kMessage;
    EXPECT_FALSE(in.truncated());
  }
  return w;
}

class McapTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // The fixtures are a FIXTURES_REQUIRED dependency: without them the run is broken.
    if (fixtures().empty()) GTEST_FAIL() << "DTEACH_ROSBAG_FIXTURES not set: run through ctest";
  }
};

TEST_F(McapTest, EveryCompressionDecompressesToEveryMessage) {
  for (const std::string c : {"none", "lz4", "zstd"}) {
    const Walk w = walk(file_bytes(fixtures() / "session" / ("bag_" + c) / ("bag_" + c + "_0.mcap")));
    EXPECT_EQ(w.messages, 8011) << c;
    EXPECT_GT(w.chunks, 1) << c;
    EXPECT_EQ(w.chunk_indexes, w.chunks) << c;  // with summary: one index per chunk
    EXPECT_TRUE(w.footer);
    ASSERT_EQ(w.compressions.size(), 1u);
    EXPECT_EQ(w.compressions.begin()->first, c == "none" ? "" : c);
  }
}

TEST_F(McapTest, WithoutSummaryNoChunkIndexes) {
  const Walk w = walk(file_bytes(fixtures() / "session" / "nosummary.mcap"));
  EXPECT_EQ(w.messages, 8011);
  EXPECT_EQ(w.chunk_indexes, 0);
}

TEST_F(McapTest, FlippedByteIsACrcMismatch) {
  const auto file = file_bytes(fixtures() / "bad" / "crc.mcap");
  RecordIterator it(std::span<const std::uint8_t>(file).subspan(8));
  RecordView r;
  while (it.next(r) && r.opcode != kChunk) {
  }
  ASSERT_EQ(r.opcode, kChunk);
  std::vector<std::uint8_t> out;
  try {
    decompress(parse_chunk(r.content), out);
    FAIL() << "a corrupted chunk passed its CRC";
  } catch (const RecordError& e) {
    EXPECT_NE(std::string(e.what()).find("chunk CRC mismatch"), std::string::npos) << e.what();
  }
}

TEST_F(McapTest, UnknownCompressionNamed) {
  const auto file = file_bytes(fixtures() / "bad" / "compression.mcap");
  RecordIterator it(std::span<const std::uint8_t>(file).subspan(8));
  RecordView r;
  while (it.next(r) && r.opcode != kChunk) {
  }
  std::vector<std::uint8_t> out;
  try {
    decompress(parse_chunk(r.content), out);
    FAIL();
  } catch (const RecordError& e) {
    EXPECT_STREQ(e.what(), "unknown chunk compression 'brotli' (expected none, lz4 or zstd)");
  }
}

TEST_F(McapTest, CutFileStopsAtAnIncompleteRecord) {
  const auto file = file_bytes(fixtures() / "bad" / "truncated.mcap");
  RecordIterator it(std::span<const std::uint8_t>(file).subspan(8));
  RecordView r;
  int chunks = 0;
  while (it.next(r)) chunks += r.opcode == kChunk;
  EXPECT_TRUE(it.truncated());
  // make_bags.mjs cut the last chunk in half: the others are complete.
  std::ifstream meta(fixtures() / "bad" / "truncated.json");
  std::string json((std::istreambuf_iterator<char>(meta)), std::istreambuf_iterator<char>());
  const auto at = json.find("\"chunks\":");
  ASSERT_NE(at, std::string::npos);
  EXPECT_EQ(chunks + 1, std::stoi(json.substr(at + 9)));
}

TEST(McapRecords, FieldPastTheEndIsARecordError) {
  const std::vector<std::uint8_t> content = {1, 0, 2, 0, 200, 0, 0, 0, 'a'};
  EXPECT_THROW((void)parse_channel(content), RecordError);
  ChunkHeader h;
  h.uncompressed_size = kMaxChunkBytes + 1;
  std::vector<std::uint8_t> out;
  EXPECT_THROW(decompress(h, out), RecordError);
}

TEST(McapRecords, Crc32OfTheCheckString) {
  const std::string s = "123456789";  // the CRC-32 check value is 0xCBF43926
  EXPECT_EQ(crc32({reinterpret_cast<const std::uint8_t*>(s.data()), s.size()}), 0xCBF43926u);
}

}  // namespace
