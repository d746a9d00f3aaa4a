// ROS 2 bag reader on raw MCAP bytes (the input is the .mcap file): records, chunk decompression
// (none, lz4, zstd), CRCs, CDR decoding. Seeds: tests/log/rosbag/make_bags.mjs tiny (written by
// @mcap/core): a cut recording, a CRC mismatch, an unknown compression, a wrong schema, a missing
// joint, two candidate topics.
#include "fuzz_common.hpp"
#include "log_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const dteach::fuzz::ScratchFile file("log.mcap");
  const auto& path = file.write(data, size);
  dteach::fuzz::expect_documented_errors_only(
      [&] { dteach::fuzz::read_every_log(path, size % 2 == 1); });
  return 0;
}
