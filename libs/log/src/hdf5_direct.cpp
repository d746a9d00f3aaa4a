// HDF5 back-end: the reader's direct chunk path (hdf5_direct.hpp).
#include "hdf5_direct.hpp"

#include <libdeflate.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <limits>
#include <mutex>
#include <string_view>
#include <thread>
#include <vector>

#include "dteach/core/worker_pool.hpp"

namespace dteach::log::detail::hdf5 {

namespace {

std::atomic<long long> g_decoded{0};

// Below this many decoded bytes in one batch, waking the workers costs more than it saves.
constexpr std::size_t kParallelBytes = std::size_t{256} << 10;
constexpr unsigned kMaxThreads = 8;

bool direct_enabled() {
  const char* v = std::getenv("DTEACH_HDF5_DIRECT_CHUNKS");
  return v == nullptr || std::string_view(v) != "0";
}

/// Undoes H5Z_filter_shuffle: byte j of element i was stored at j * n + i.
template <std::size_t E>
void unshuffle_fixed(const unsigned char* in, unsigned char* out, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    unsigned char* e = out + i * E;
    for (std::size_t j = 0; j < E; ++j) e[j] = in[j * n + i];
  }
}

void unshuffle(const unsigned char* in, unsigned char* out, std::size_t bytes, std::size_t elem) {
  const std::size_t n = bytes / elem;
  // HDF5 leaves one element, or one-byte elements, as they are.
  if (elem <= 1 || n <= 1) {
    std::memcpy(out, in, bytes);
    return;
  }
  if (elem == 8) {
    unshuffle_fixed<8>(in, out, n);
  } else if (elem == 4) {
    unshuffle_fixed<4>(in, out, n);
  } else {
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < elem; ++j) out[i * elem + j] = in[j * n + i];
  }
  std::memcpy(out + n * elem, in + n * elem, bytes - n * elem);
}

/// One libdeflate decompressor and scratch buffer per thread.
struct Decoder {
  libdeflate_decompressor* inflater = libdeflate_alloc_decompressor();
  std::vector<unsigned char> scratch;
  Decoder() = default;
  Decoder(const Decoder&) = delete;
  Decoder& operator=(const Decoder&) = delete;
  ~Decoder() { libdeflate_free_decompressor(inflater); }
};

/// One raw chunk to decode into `out` (chunk_bytes of the plan).
struct Job {
  const ChunkPlan* plan = nullptr;
  const unsigned char* raw = nullptr;  // owned by the reader's raw slots
  std::size_t raw_size = 0;
  std::uint32_t mask = 0;
  unsigned char* out = nullptr;
  std::size_t request = 0;
  bool ok = false;
};

/// Decodes one chunk as the pipeline shuffle -> deflate would be undone, skipping the filters
/// its mask marks as not applied. False when the data do not decode to exactly one chunk.
bool decode(const Job& job) noexcept {
  try {
    thread_local Decoder decoder;
    const ChunkPlan& p = *job.plan;
    const std::size_t bytes = p.chunk_bytes();
    const bool shuffled = p.shuffle >= 0 && (job.mask & (1U << p.shuffle)) == 0;
    const bool deflated = p.deflate >= 0 && (job.mask & (1U << p.deflate)) == 0;
    const unsigned char* plain = job.raw;
    if (deflated) {
      if (decoder.inflater == nullptr) return false;
      unsigned char* to = job.out;
      if (shuffled) {
        decoder.scratch.resize(bytes);
        to = decoder.scratch.data();
      }
      if (libdeflate_zlib_decompress(decoder.inflater, job.raw, job.raw_size, to, bytes,
                                     nullptr) != LIBDEFLATE_SUCCESS)
        return false;
      if (!shuffled) return true;
      plain = to;
    } else if (job.raw_size != bytes) {
      return false;
    }
    if (shuffled) {
      unshuffle(plain, job.out, bytes, p.elem);
    } else {
      std::memcpy(job.out, plain, bytes);
    }
    return true;
  } catch (...) {  // scratch allocation: the request falls back to H5Dread
    return false;
  }
}

}  // namespace

long long direct_chunks_decoded() noexcept { return g_decoded.load(); }

/// Largest chunk decoded directly [bytes]; the writer's default, 4096 rows, is a few hundred kB.
constexpr std::size_t kMaxDirectChunkBytes = std::size_t{64} << 20;

std::optional<ChunkPlan> plan_direct(const Dataset& d, hid_t mem_type, int cols) {
  if (!direct_enabled()) return std::nullopt;
  const std::size_t rank = cols > 0 ? 2 : 1;
  if (d.dims.size() != rank || (rank == 2 && d.dims[1] != static_cast<hsize_t>(cols)))
    return std::nullopt;
  if (H5Tequal(d.type.get(), mem_type) <= 0) return std::nullopt;
  const Handle dcpl(H5Dget_create_plist(d.ds.get()), H5Pclose);
  if (!dcpl.valid() || H5Pget_layout(dcpl.get()) != H5D_CHUNKED) return std::nullopt;
  std::array<hsize_t, H5S_MAX_RANK> chunk{};
  if (H5Pget_chunk(dcpl.get(), H5S_MAX_RANK, chunk.data()) != static_cast<int>(rank))
    return std::nullopt;
  // Chunks of whole rows only: then a chunk is a run of rows, contiguous in the caller's buffer.
  if (chunk[0] < 1 || (rank == 2 && chunk[1] != d.dims[1])) return std::nullopt;
  ChunkPlan plan;
  plan.chunk_rows = chunk[0];
  plan.elem = H5Tget_size(d.type.get());
  plan.row_bytes = plan.elem * (rank == 2 ? static_cast<std::size_t>(cols) : 1);
  if (plan.elem == 0) return std::nullopt;
  // The decode buffer holds one whole chunk: a chunk far larger than any dteach writer makes (a
  // crafted file may claim up to HDF5's 4 GiB) is left to H5Dread rather than allocated here.
  if (plan.chunk_bytes() > kMaxDirectChunkBytes) return std::nullopt;
  // Only shuffle then deflate (either, both or none): the pipeline the chunks are decoded by.
  const int filters = H5Pget_nfilters(dcpl.get());
  if (filters < 0 || filters > 2) return std::nullopt;
  for (int i = 0; i < filters; ++i) {
    unsigned flags = 0;
    std::array<unsigned, 8> cd{};
    std::size_t cd_n = cd.size();
    std::array<char, 64> name{};
    unsigned config = 0;
    const H5Z_filter_t id = H5Pget_filter2(dcpl.get(), static_cast<unsigned>(i), &flags, &cd_n,
                                           cd.data(), name.size(), name.data(), &config);
    if (id == H5Z_FILTER_SHUFFLE && plan.shuffle < 0 && plan.deflate < 0 &&
        (cd_n == 0 || cd[0] == plan.elem)) {
      plan.shuffle = i;
    } else if (id == H5Z_FILTER_DEFLATE && plan.deflate < 0) {
      plan.deflate = i;
    } else {
      H5Eclear2(H5E_DEFAULT);
      return std::nullopt;
    }
  }
  return plan;
}

namespace {

/// One pool for the process, started on the first batch large enough to share. A batch waits
/// only for the workers that joined it: these batches are many and short
/// (WorkerPool::Wait::joined_workers). WorkerPool runs one loop at a time, so a reader takes the
/// pool only when no other reader holds it and decodes on its own thread otherwise: readers on
/// several threads (check_logs, scoring's log readers) then add at most one pool of workers to
/// their own threads, instead of one pool each.
struct SharedPool {
  std::mutex busy;
  WorkerPool pool{
      static_cast<int>(std::clamp(std::thread::hardware_concurrency(), 1U, kMaxThreads)),
      WorkerPool::Wait::joined_workers};
};

SharedPool& shared_pool() {
  static SharedPool shared;
  return shared;
}

/// fn(j) for every j in [0, count): on the shared pool when it is free, else on this thread.
void decode_all(std::size_t count, const std::function<void(std::size_t)>& fn) {
  SharedPool& shared = shared_pool();
  const std::unique_lock<std::mutex> lock(shared.busy, std::try_to_lock);
  if (lock.owns_lock()) {
    shared.pool.run(count, fn);
  } else {
    for (std::size_t j = 0; j < count; ++j) fn(j);
  }
}

}  // namespace

struct ChunkReader::Impl {
  /// The last partly read chunk of one dataset.
  struct Cache {
    const Dataset* d = nullptr;
    hsize_t chunk = std::numeric_limits<hsize_t>::max();
    std::vector<unsigned char> bytes;
  };
  /// Rows of a decoded chunk still to be copied into a request's buffer.
  struct Copy {
    std::size_t request;
    const unsigned char* from;
    unsigned char* to;
    std::size_t bytes;
  };

  Cache& cache_of(const Dataset* d) {
    for (Cache& c : caches)
      if (c.d == d) return c;
    caches.push_back({d, std::numeric_limits<hsize_t>::max(), {}});
    return caches.back();
  }
  /// The raw buffer of the next job, reused between batches.
  std::vector<unsigned char>& raw_slot(std::size_t i) {
    if (raws.size() <= i) raws.resize(i + 1);
    return raws[i];
  }
  std::vector<unsigned char>& temp_slot(std::size_t i) {
    if (temps.size() <= i) temps.resize(i + 1);
    return temps[i];
  }

  std::vector<Cache> caches;  // few datasets: a linear search
  std::vector<std::vector<unsigned char>> raws;
  std::vector<std::vector<unsigned char>> temps;
  std::vector<Job> jobs;
  std::vector<Copy> copies;
};

ChunkReader::ChunkReader() : impl_(std::make_unique<Impl>()) {}
ChunkReader::~ChunkReader() = default;

void ChunkReader::read(std::span<const RowRequest> requests, Index first, Index rows,
                       const Where& where) {
  Impl& m = *impl_;
  m.jobs.clear();
  m.copies.clear();
  std::vector<bool> fallback(requests.size(), false);
  std::size_t temps = 0;
  std::size_t decoded_bytes = 0;
  long long plain = 0;  // unfiltered chunks read in place
  const auto f = static_cast<hsize_t>(first);
  const auto end = f + static_cast<hsize_t>(rows);
  for (std::size_t i = 0; i < requests.size(); ++i) {
    const RowRequest& r = requests[i];
    if (r.plan == nullptr) {
      read_rows(*r.d, r.mem_type, r.buf, first, rows, r.cols, where);
      continue;
    }
    const ChunkPlan& p = *r.plan;
    const std::size_t chunk_bytes = p.chunk_bytes();
    Impl::Cache& cache = m.cache_of(r.d);
    const std::size_t jobs_before = m.jobs.size();
    const std::size_t copies_before = m.copies.size();
    const hsize_t k0 = f / p.chunk_rows;
    const hsize_t k1 = (end - 1) / p.chunk_rows;
    for (hsize_t k = k0; k <= k1 && !fallback[i]; ++k) {
      const hsize_t c0 = k * p.chunk_rows;
      const hsize_t r0 = std::max(f, c0);
      const hsize_t r1 = std::min(end, c0 + p.chunk_rows);
      auto* dst = static_cast<unsigned char*>(r.buf) + (r0 - f) * p.row_bytes;
      const std::size_t part = (r1 - r0) * p.row_bytes;
      const std::size_t skip = (r0 - c0) * p.row_bytes;
      unsigned char* target = dst;
      if (r1 - r0 != p.chunk_rows) {
        if (cache.chunk == k) {  // copied now: the cache may take another chunk below
          std::memcpy(dst, cache.bytes.data() + skip, part);
          continue;
        }
        // The chunk the next block starts in goes to the cache, an earlier one to a temporary.
        std::vector<unsigned char>& buf = k == k1 ? cache.bytes : m.temp_slot(temps++);
        if (k == k1) cache.chunk = k;
        buf.resize(chunk_bytes);
        target = buf.data();
        m.copies.push_back({i, target + skip, dst, part});
      }
      std::array<hsize_t, 2> offset = {c0, 0};
      hsize_t stored = 0;
      std::uint32_t mask = 0;
      // An unallocated chunk (fill value) or one larger than any filter would leave: H5Dread.
      bool ok = H5Dget_chunk_storage_size(r.d->ds.get(), offset.data(), &stored) >= 0 &&
                stored > 0 && stored <= chunk_bytes + chunk_bytes / 64 + 1024;
      if (ok && p.shuffle < 0 && p.deflate < 0) {
        // Unfiltered: the stored chunk is the rows themselves, read in place.
        ok = stored == chunk_bytes &&
             H5Dread_chunk(r.d->ds.get(), H5P_DEFAULT, offset.data(), &mask, target) >= 0;
        if (ok) ++plain;
      } else if (ok) {
        std::vector<unsigned char>& raw = m.raw_slot(m.jobs.size());
        raw.resize(stored);
        ok = H5Dread_chunk(r.d->ds.get(), H5P_DEFAULT, offset.data(), &mask, raw.data()) >= 0;
        if (ok) {
          m.jobs.push_back({&p, raw.data(), raw.size(), mask, target, i, false});
          decoded_bytes += chunk_bytes;
        }
      }
      if (!ok) {
        H5Eclear2(H5E_DEFAULT);
        fallback[i] = true;
        break;
      }
    }
    if (fallback[i]) {
      m.jobs.resize(jobs_before);
      m.copies.resize(copies_before);
    }
  }

  auto run = [&m](std::size_t j) { m.jobs[j].ok = decode(m.jobs[j]); };
  if (m.jobs.size() > 1 && decoded_bytes >= kParallelBytes) {
    decode_all(m.jobs.size(), run);
  } else {
    for (std::size_t j = 0; j < m.jobs.size(); ++j) run(j);
  }
  for (const Job& j : m.jobs) {
    if (!j.ok) fallback[j.request] = true;
  }
  g_decoded += static_cast<long long>(m.jobs.size()) + plain;
  for (const Impl::Copy& c : m.copies) {
    if (!fallback[c.request]) std::memcpy(c.to, c.from, c.bytes);
  }
  for (std::size_t i = 0; i < requests.size(); ++i) {
    if (!fallback[i]) continue;
    const RowRequest& r = requests[i];
    m.cache_of(r.d).chunk = std::numeric_limits<hsize_t>::max();
    read_rows(*r.d, r.mem_type, r.buf, first, rows, r.cols, where);
  }
}

}  // namespace dteach::log::detail::hdf5
