#pragma once
/// Private to the HDF5 back-end: the writer's own chunk filtering. For the built-in codecs
/// (deflate, none) the writer shuffles and deflates each chunk itself, exactly as HDF5's shuffle
/// and deflate filters would (tests/log/hdf5_chunks_test.cpp compares the bytes), and stores it
/// with H5Dwrite_chunk. This needs no HDF5 call, so threads other than the writer's can compress
/// (encode_hdf5_log), and the file is the same whichever thread compressed.
#include <cstddef>
#include <array>
#include <bit>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "dteach/log/io.hpp"

namespace dteach::log::detail::hdf5 {

/// One stored chunk: the bytes as written to the file and HDF5's filter mask (bit i set = filter
/// i of the pipeline was skipped).
struct Chunk {
  std::vector<unsigned char> bytes;
  std::uint32_t filter_mask = 0;
};

// Chunks are encoded from memory as the file's types are stored.
static_assert(std::endian::native == std::endian::little,
              "chunks are encoded from memory as the file's little-endian types");

/// The stored chunks of one dataset of an encoded log: the whole chunks, then the last, partial
/// one (zero-padded as HDF5 pads it) when the rows do not fill it.
struct DatasetChunks {
  std::vector<Chunk> whole;
  std::optional<Chunk> tail;
};


/// Whether the writer filters chunks itself (deflate, none) rather than leaving it to HDF5's
/// filter pipeline (the lz4 / zstd plugins).
[[nodiscard]] bool writer_encodes(const Hdf5WriteOptions& options) noexcept;

/// Encodes one whole chunk (`raw`, elements of `elem_size` bytes) as the pipeline of `options`
/// (shuffle, then deflate at deflate_level) would. `scratch` is reused between calls.
void encode_chunk(std::span<const unsigned char> raw, std::size_t elem_size,
                  const Hdf5WriteOptions& options, Chunk& out, std::vector<unsigned char>& scratch);

/// The chunk rows of a log: options.chunk_rows, capped at the log's length when known.
[[nodiscard]] Index chunk_rows_for(const Hdf5WriteOptions& options, Index rows_hint) noexcept;

}  // namespace dteach::log::detail::hdf5

namespace dteach::log {

struct Hdf5EncodedLog::Data {
  JointLog log;
  Hdf5WriteOptions options;
  Index chunk_rows = 0;
  bool encoded = false;  ///< false: a plugin codec, written through HDF5's filters
  detail::hdf5::DatasetChunks t;
  std::array<detail::hdf5::DatasetChunks, kChannelCount> channels;
  detail::hdf5::DatasetChunks state;
};

}  // namespace dteach::log
