// HDF5 back-end: the writer's chunk filters (hdf5_chunks.hpp), byte for byte those of HDF5.
#include "hdf5_chunks.hpp"

#include <zlib.h>

#include <algorithm>
#include <utility>
#include <string>

#include "dteach/core/error.hpp"

namespace dteach::log::detail::hdf5 {

bool writer_encodes(const Hdf5WriteOptions& options) noexcept {
  return options.codec == Hdf5Codec::deflate;
}

Index chunk_rows_for(const Hdf5WriteOptions& options, Index rows_hint) noexcept {
  return rows_hint > 0 ? std::min(options.chunk_rows, rows_hint) : options.chunk_rows;
}

void encode_chunk(std::span<const unsigned char> raw, std::size_t elem_size,
                  const Hdf5WriteOptions& options, Chunk& out,
                  std::vector<unsigned char>& scratch) {
  out.filter_mask = 0;
  if (options.deflate_level == 0) {  // no pipeline at all (create_dataset sets no filter)
    out.bytes.assign(raw.begin(), raw.end());
    return;
  }
  std::span<const unsigned char> src = raw;
  // H5Z_filter_shuffle: byte j of element i goes to j * n + i; it leaves a buffer of one element
  // or one-byte elements as it is, which is the same permutation.
  if (options.shuffle && elem_size > 1) {
    const std::size_t n = raw.size() / elem_size;
    scratch.resize(raw.size());
    for (std::size_t i = 0; i < n; ++i) {
      const unsigned char* e = raw.data() + i * elem_size;
      for (std::size_t j = 0; j < elem_size; ++j) scratch[j * n + i] = e[j];
    }
    // Trailing bytes of a partial element are copied as they are (none for whole elements).
    std::copy(raw.begin() + static_cast<std::ptrdiff_t>(n * elem_size), raw.end(),
              scratch.begin() + static_cast<std::ptrdiff_t>(n * elem_size));
    src = scratch;
  }
  // H5Z_filter_deflate: compress2 at the level into a compressBound buffer, kept whatever its
  // size.
  uLongf size = compressBound(static_cast<uLong>(src.size()));
  out.bytes.resize(size);
  const int status = compress2(out.bytes.data(), &size, src.data(), static_cast<uLong>(src.size()),
                               options.deflate_level);
  if (status != Z_OK) {
    throw IoError("HDF5 writer: zlib compress2 failed (status " + std::to_string(status) + ")");
  }
  out.bytes.resize(size);
}

}  // namespace dteach::log::detail::hdf5

namespace dteach::log {

using namespace detail::hdf5;

Hdf5EncodedLog::Hdf5EncodedLog() : d_(std::make_unique<Data>()) {}
Hdf5EncodedLog::~Hdf5EncodedLog() = default;
Hdf5EncodedLog::Hdf5EncodedLog(Hdf5EncodedLog&&) noexcept = default;
Hdf5EncodedLog& Hdf5EncodedLog::operator=(Hdf5EncodedLog&&) noexcept = default;
const JointLog& Hdf5EncodedLog::log() const noexcept { return d_->log; }

namespace {

/// Rows of `n` x `row_bytes` bytes cut into chunks of `chunk_rows`, each encoded.
DatasetChunks encode_rows(const void* data, Index n, std::size_t row_bytes, std::size_t elem,
                          Index chunk_rows, const Hdf5WriteOptions& options) {
  DatasetChunks out;
  std::vector<unsigned char> scratch;
  const auto* p = static_cast<const unsigned char*>(data);
  const std::size_t chunk_bytes = static_cast<std::size_t>(chunk_rows) * row_bytes;
  Index r = 0;
  for (; r + chunk_rows <= n; r += chunk_rows) {
    encode_chunk({p + static_cast<std::size_t>(r) * row_bytes, chunk_bytes}, elem, options,
                 out.whole.emplace_back(), scratch);
  }
  if (r < n) {
    std::vector<unsigned char> padded(chunk_bytes, 0);
    std::copy_n(p + static_cast<std::size_t>(r) * row_bytes,
                static_cast<std::size_t>(n - r) * row_bytes, padded.begin());
    out.tail.emplace();
    encode_chunk(padded, elem, options, *out.tail, scratch);
  }
  return out;
}

}  // namespace

Hdf5EncodedLog encode_hdf5_log(JointLog log, const Hdf5WriteOptions& options) {
  options.validate();
  Hdf5EncodedLog e;
  Hdf5EncodedLog::Data& d = *e.d_;
  d.options = options;
  d.encoded = writer_encodes(options);
  const Index n = log.samples.rows();
  d.chunk_rows = chunk_rows_for(options, n);
  if (d.encoded && n > 0) {
    const SampleBlock& b = log.samples;
    const auto dof = static_cast<std::size_t>(log.layout.dof);
    d.t = encode_rows(b.t.data(), n, sizeof(double), sizeof(double), d.chunk_rows, options);
    for (Channel c : kAllChannels) {
      if (!log.layout.has_channel(c) || b[c].rows() != n) continue;
      d.channels[static_cast<std::size_t>(c)] = encode_rows(
          b[c].data(), n, dof * sizeof(double), sizeof(double), d.chunk_rows, options);
    }
    if (log.layout.has_state && b.state.size() == n) {
      d.state = encode_rows(b.state.data(), n, sizeof(std::int32_t), sizeof(std::int32_t),
                            d.chunk_rows, options);
    }
  }
  d.log = std::move(log);
  return e;
}

}  // namespace dteach::log
