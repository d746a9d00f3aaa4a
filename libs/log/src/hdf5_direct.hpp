#pragma once
/// Private to the HDF5 back-end: the reader's direct chunk path. For datasets stored the way
/// dteach's writer (and h5py, and the old default) store them - chunks of whole rows, filtered by
/// shuffle and/or deflate or not at all, of the type the reader asks for - the raw chunks are
/// fetched with H5Dread_chunk on the reader's thread and decoded (libdeflate, then unshuffle) on
/// all cores, by one pool of workers for the process (a reader finding it taken by another
/// reader's batch decodes on its own thread). zlib's inflate was the cost of a compressed read;
/// libdeflate decodes the same zlib streams about twice as fast, and chunks decode independently
/// into disjoint rows, so the result is the same bits whichever thread decoded which chunk.
///
/// Anything else - contiguous or compact layout, other filters, another file type, an
/// unallocated chunk (fill values), a chunk the decoder refuses - goes through H5Dread as before,
/// so its values and error messages are HDF5's. DTEACH_HDF5_DIRECT_CHUNKS=0 in the environment
/// turns the direct path off (the benchmark and the tests compare both paths).
#include <hdf5.h>

#include <cstddef>
#include <memory>
#include <optional>
#include <span>

#include "hdf5_common.hpp"

namespace dteach::log::detail::hdf5 {

/// How the chunks of one dataset are decoded by the direct path.
struct ChunkPlan {
  hsize_t chunk_rows = 0;     ///< rows per chunk
  std::size_t elem = 0;       ///< bytes of one element
  std::size_t row_bytes = 0;  ///< decoded bytes of one row
  /// Index of the shuffle / deflate filter in the pipeline (its bit in a chunk's filter mask),
  /// -1 when the pipeline has none.
  int shuffle = -1;
  int deflate = -1;
  [[nodiscard]] std::size_t chunk_bytes() const noexcept {
    return static_cast<std::size_t>(chunk_rows) * row_bytes;
  }
};

/// The direct plan of `d` read as `mem_type` in rows of `cols` values (0 = a 1-D dataset);
/// nullopt when the direct path is off or does not handle the dataset's storage.
[[nodiscard]] std::optional<ChunkPlan> plan_direct(const Dataset& d, hid_t mem_type, int cols);

/// Chunks decoded by the direct path in this process so far (the tests check that it ran).
[[nodiscard]] long long direct_chunks_decoded() noexcept;

/// One dataset of a batch read: rows [first, first + rows) into `buf`.
struct RowRequest {
  Dataset* d = nullptr;
  const ChunkPlan* plan = nullptr;  ///< nullptr: read through H5Dread
  hid_t mem_type = H5I_INVALID_HID;
  void* buf = nullptr;
  int cols = 0;
};

/// Reads the same rows of several datasets, decoding the direct ones' chunks in parallel. Keeps
/// the last partly read chunk of each dataset so block reads inside a chunk decode it once.
class ChunkReader {
 public:
  ChunkReader();
  ~ChunkReader();
  ChunkReader(const ChunkReader&) = delete;
  ChunkReader& operator=(const ChunkReader&) = delete;

  /// Rows [first, first + rows) of every request; InputError as read_rows for a failed read.
  void read(std::span<const RowRequest> requests, Index first, Index rows, const Where& where);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dteach::log::detail::hdf5
