// HDF5 back-end: the streaming writer (Hdf5Writer), which publishes its file only on commit()
// and reserves disk space ahead of HDF5 so that a full disk is our error, never HDF5's.
#include <fcntl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "dteach/core/atomic_file.hpp"
#include "hdf5_chunks.hpp"
#include "hdf5_common.hpp"

namespace dteach::log {

namespace fs = std::filesystem;
using namespace detail::hdf5;

namespace {

constexpr std::array<const char*, 5> kKnownGroupAttrs = {"robot", "dof", "nominal_rate_hz",
                                                         "source", "schema_version"};
// Room the writer keeps on disk for HDF5's metadata (object headers, chunk indexes, superblock)
// beyond what the rows need; see Impl::reserve.
constexpr std::uint64_t kMetadataReserve = std::uint64_t{2} << 20;

}  // namespace

struct Hdf5Writer::Impl {
  Impl(fs::path target, Hdf5WriteOptions o) : out(std::move(target)), options(o) {}
  ~Impl() {
    // Also reached when the constructor throws: close quietly, HDF5 must not print.
    QuietErrors quiet;
    close_log();
    file.reset();
    if (space_fd >= 0) ::close(space_fd);
  }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  // Declaration order is destruction order in reverse: datasets, then the file, then the
  // AtomicOutput that deletes the temporary file, which must already be closed.
  AtomicOutput out;
  Hdf5WriteOptions options;
  Handle file;
  int space_fd = -1;  ///< the temporary, opened for reserve(); -1 = no reservation
  std::uint64_t cache_bytes = 0;  ///< chunk caches of the open log's datasets [bytes]
  std::set<std::string> written;
  bool committed = false;
  bool broken = false;

  bool in_log = false;
  Metadata meta;
  Layout layout;
  Handle group;
  Handle t_ds;
  std::array<Handle, kChannelCount> channel_ds;
  Handle state_ds;
  /// A dataset's chunk being filled when the writer encodes its chunks (writer_encodes).
  struct Stream {
    std::vector<unsigned char> pending;  ///< one chunk, the first pending_rows rows filled
    Index pending_rows = 0;
    Index chunks = 0;                    ///< chunks written
    const Chunk* ready_tail = nullptr;   ///< write_encoded's last chunk, written by end_log
  };
  Stream t_st;
  std::array<Stream, kChannelCount> channel_st;
  Stream state_st;
  Chunk encoded;  ///< the chunk being written
  std::vector<unsigned char> scratch;
  Index chunk_rows = 0;  ///< of the open log (chunk_rows_for)
  Index rows = 0;
  double t_first = 0.0;
  std::optional<SampleValidator> validator;

  [[nodiscard]] Where where() const {
    Where w;
    w.file = out.target().string();
    w.log = in_log ? meta.name : std::string();
    return w;
  }
  [[nodiscard]] Where where_for(const std::string& log) const {
    Where w;
    w.file = out.target().string();
    w.log = log;
    return w;
  }
  [[noreturn]] void misuse(const std::string& what) const {
    throw Error(context_message(where(), "HDF5 writer: " + what));
  }
  [[noreturn]] void io_fail(const std::string& what) {
    broken = true;
    throw IoError(context_message(
        where(), what + " in '" + out.temp_path().string() + "' (" + hdf5_detail() + ")"));
  }
  /// Refuses a block that does not fit the open log (misuse) or fails validation (InputError);
  /// notes the log's first timestamp.
  void check_block(const SampleBlock& block);
  void usable() const {
    if (committed) misuse("already committed");
    if (broken) misuse("unusable after an earlier error; nothing will be written");
  }

  void write_string_attr(hid_t obj, const std::string& name, const std::string& value) {
    Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
    Handle space(H5Screate(H5S_SCALAR), H5Sclose);
    Handle acpl(H5Pcreate(H5P_ATTRIBUTE_CREATE), H5Pclose);
    if (!type.valid() || !space.valid() || !acpl.valid() ||
        H5Tset_size(type.get(), H5T_VARIABLE) < 0 || H5Tset_cset(type.get(), H5T_CSET_UTF8) < 0 ||
        H5Pset_char_encoding(acpl.get(), H5T_CSET_UTF8) < 0) {
      io_fail("cannot prepare string attribute " + squote(name));
    }
    Handle attr(H5Acreate2(obj, name.c_str(), type.get(), space.get(), acpl.get(), H5P_DEFAULT),
                H5Aclose);
    const char* p = value.c_str();
    if (!attr.valid() || H5Awrite(attr.get(), type.get(), &p) < 0) {
      io_fail("cannot write attribute " + squote(name));
    }
  }

  void write_scalar_attr(hid_t obj, const char* name, hid_t file_type, hid_t mem_type,
                         const void* value) {
    Handle space(H5Screate(H5S_SCALAR), H5Sclose);
    Handle attr(H5Acreate2(obj, name, file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    if (!attr.valid() || H5Awrite(attr.get(), mem_type, value) < 0) {
      io_fail("cannot write attribute " + squote(name));
    }
  }

  /// An empty, extendible, chunked dataset of `cols` columns (0 = 1-D).
  Handle create_dataset(const char* name, hid_t file_type, int cols) {
    const int rank = cols > 0 ? 2 : 1;
    const std::array<hsize_t, 2> dims = {0, static_cast<hsize_t>(cols)};
    const std::array<hsize_t, 2> maxdims = {H5S_UNLIMITED, static_cast<hsize_t>(cols)};
    const std::array<hsize_t, 2> chunk = {static_cast<hsize_t>(chunk_rows),
                                          static_cast<hsize_t>(cols)};
    Handle space(H5Screate_simple(rank, dims.data(), maxdims.data()), H5Sclose);
    Handle dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    Handle dapl(H5Pcreate(H5P_DATASET_ACCESS), H5Pclose);
    // No object timestamps: the same logs must give a byte-identical file (reproducible datasets).
    if (!space.valid() || !dcpl.valid() || !dapl.valid() ||
        H5Pset_chunk(dcpl.get(), rank, chunk.data()) < 0 ||
        H5Pset_obj_track_times(dcpl.get(), 0) < 0) {
      io_fail("cannot prepare dataset " + squote(name));
    }
    // Shuffle only helps the compressor that follows it, so it is skipped without compression.
    // The pipeline is what a reader sees (h5dump -p); chunks the writer encodes itself must
    // match it (encode_chunk).
    if (const PluginFilter* f = plugin_filter(options.codec)) {
      if ((options.shuffle && H5Pset_shuffle(dcpl.get()) < 0) ||
          H5Pset_filter(dcpl.get(), f->id, H5Z_FLAG_MANDATORY, 0, nullptr) < 0) {
        io_fail("cannot set the compression filters of dataset " + squote(name));
      }
    } else if (options.deflate_level > 0) {
      if ((options.shuffle && H5Pset_shuffle(dcpl.get()) < 0) ||
          H5Pset_deflate(dcpl.get(), static_cast<unsigned>(options.deflate_level)) < 0) {
        io_fail("cannot set the compression filters of dataset " + squote(name));
      }
    }
    // Through HDF5's filters (plugins), the chunk being filled must stay cached across appends,
    // or each partial append would re-inflate and re-deflate it.
    const size_t chunk_bytes = static_cast<size_t>(chunk_rows) *
                               static_cast<size_t>(std::max(cols, 1)) * H5Tget_size(file_type);
    const size_t cache = std::max(kDefaultChunkCache, 2 * chunk_bytes);
    cache_bytes += cache;
    if (H5Pset_chunk_cache(dapl.get(), H5D_CHUNK_CACHE_NSLOTS_DEFAULT, cache, 1.0) < 0) {
      io_fail("cannot size the chunk cache of dataset " + squote(name));
    }
    Handle ds(
        H5Dcreate2(group.get(), name, file_type, space.get(), H5P_DEFAULT, dcpl.get(), dapl.get()),
        H5Dclose);
    if (!ds.valid()) io_fail("cannot create dataset " + squote(name));
    return ds;
  }

  void set_extent(hid_t ds, const char* name, Index total, int cols) {
    const std::array<hsize_t, 2> extent = {static_cast<hsize_t>(total),
                                           static_cast<hsize_t>(cols)};
    if (H5Dset_extent(ds, extent.data()) < 0) io_fail("cannot extend dataset " + squote(name));
  }

  void write_chunk(hid_t ds, const char* name, Stream& st, const Chunk& c) {
    const std::array<hsize_t, 2> offset = {static_cast<hsize_t>(st.chunks * chunk_rows), 0};
    if (H5Dwrite_chunk(ds, H5P_DEFAULT, c.filter_mask, offset.data(), c.bytes.size(),
                       c.bytes.data()) < 0) {
      io_fail("cannot write chunk " + std::to_string(st.chunks) + " of dataset " + squote(name));
    }
    ++st.chunks;
  }

  /// append_rows for chunks the writer encodes: whole chunks straight from `buf`, the rest
  /// through the stream's pending chunk.
  void append_encoding(hid_t ds, Stream& st, const char* name, const void* buf, Index n,
                       int cols, std::size_t elem) {
    set_extent(ds, name, rows + n, cols);
    const std::size_t row_bytes = elem * static_cast<std::size_t>(std::max(cols, 1));
    const std::size_t chunk_bytes = static_cast<std::size_t>(chunk_rows) * row_bytes;
    const auto* p = static_cast<const unsigned char*>(buf);
    for (Index i = 0; i < n;) {
      const Index take = std::min(n - i, chunk_rows - st.pending_rows);
      const unsigned char* src = p + static_cast<std::size_t>(i) * row_bytes;
      i += take;
      if (st.pending_rows == 0 && take == chunk_rows) {
        encode_chunk({src, chunk_bytes}, elem, options, encoded, scratch);
      } else {
        st.pending.resize(chunk_bytes);
        std::copy_n(src, static_cast<std::size_t>(take) * row_bytes,
                    st.pending.begin() + static_cast<std::ptrdiff_t>(
                                             static_cast<std::size_t>(st.pending_rows) * row_bytes));
        st.pending_rows += take;
        if (st.pending_rows < chunk_rows) continue;
        st.pending_rows = 0;
        encode_chunk(st.pending, elem, options, encoded, scratch);
      }
      write_chunk(ds, name, st, encoded);
    }
  }

  /// Writes the last, partial chunk of a dataset, zero-padded as HDF5 pads an edge chunk.
  void flush_tail(hid_t ds, Stream& st, const char* name, int cols, std::size_t elem) {
    if (st.ready_tail != nullptr) {
      write_chunk(ds, name, st, *std::exchange(st.ready_tail, nullptr));
      return;
    }
    if (st.pending_rows == 0) return;
    const std::size_t row_bytes = elem * static_cast<std::size_t>(std::max(cols, 1));
    std::fill(st.pending.begin() + static_cast<std::ptrdiff_t>(
                                       static_cast<std::size_t>(st.pending_rows) * row_bytes),
              st.pending.end(), 0);
    st.pending_rows = 0;
    encode_chunk(st.pending, elem, options, encoded, scratch);
    write_chunk(ds, name, st, encoded);
  }

  void flush_tails() {
    if (!writer_encodes(options)) return;
    flush_tail(t_ds.get(), t_st, "t", 0, sizeof(double));
    for (Channel c : kAllChannels) {
      if (!layout.has_channel(c)) continue;
      const auto k = static_cast<std::size_t>(c);
      flush_tail(channel_ds[k].get(), channel_st[k], std::string(channel_name(c)).c_str(),
                 layout.dof, sizeof(double));
    }
    if (layout.has_state) flush_tail(state_ds.get(), state_st, "state", 0, sizeof(std::int32_t));
  }

  void append_rows(hid_t ds, const char* name, hid_t mem_type, const void* buf, Index n, int cols) {
    const int rank = cols > 0 ? 2 : 1;
    const std::array<hsize_t, 2> extent = {static_cast<hsize_t>(rows + n),
                                           static_cast<hsize_t>(cols)};
    const std::array<hsize_t, 2> start = {static_cast<hsize_t>(rows), 0};
    const std::array<hsize_t, 2> count = {static_cast<hsize_t>(n), static_cast<hsize_t>(cols)};
    if (H5Dset_extent(ds, extent.data()) < 0) io_fail("cannot extend dataset " + squote(name));
    Handle fspace(H5Dget_space(ds), H5Sclose);
    Handle mspace(H5Screate_simple(rank, count.data(), nullptr), H5Sclose);
    if (!fspace.valid() || !mspace.valid() ||
        H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(),
                            nullptr) < 0 ||
        H5Dwrite(ds, mem_type, mspace.get(), fspace.get(), H5P_DEFAULT, buf) < 0) {
      io_fail("cannot write rows " + std::to_string(rows) + ".." + std::to_string(rows + n - 1) +
              " of dataset " + squote(name));
    }
  }

  /// A file size limit (ulimit -f) fails HDF5's write with EFBIG just as a full disk does, and
  /// fallocate(KEEP_SIZE) does not meet it: `size` [bytes], the file's size after the next
  /// writes at most, is compared with it first, whether or not the disk space can be reserved.
  void check_size_limit(std::uint64_t size, std::uint64_t ahead) {
    struct rlimit rl {};
    if (::getrlimit(RLIMIT_FSIZE, &rl) != 0 || rl.rlim_cur == RLIM_INFINITY || size <= rl.rlim_cur)
      return;
    broken = true;
    throw IoError(context_message(
        where(), "cannot reserve " + std::to_string(ahead >> 10) +
                     " KiB for the next writes: the file could pass the process's file size "
                     "limit (ulimit -f) of " +
                     std::to_string(rl.rlim_cur >> 10) +
                     " KiB (the reservation bounds them uncompressed)"));
  }
  /// Makes sure the disk holds `ahead` bytes past the temporary's end, and blocks for every hole
  /// below it, before HDF5 writes: HDF5 must never meet a full disk itself. A write or flush that
  /// fails inside HDF5 1.10 can leave a half-destroyed file whose close at exit
  /// (H5_term_library -> H5F__close_cb) crashes the process after the error was printed; freeing
  /// space afterwards does not help (measured: the close then fails instead). Reserved here, the
  /// ENOSPC is ours, reported before HDF5 has failed anything, and what HDF5 still has to write
  /// when the writer is closed fits in the space reserved before. Filesystems without fallocate
  /// (some network ones) are written without reservation.
  void reserve(std::uint64_t ahead) {
    struct stat st {};
    const std::uint64_t have =
        ::stat(out.temp_path().c_str(), &st) == 0 ? static_cast<std::uint64_t>(st.st_size) : 0;
    check_size_limit(have + ahead, ahead);
    if (space_fd < 0) return;
    const auto want = static_cast<off_t>(have + ahead);
    if (::fallocate(space_fd, FALLOC_FL_KEEP_SIZE, 0, want) == 0) return;
    const int err = errno;
    if (err == EOPNOTSUPP || err == ENOSYS || err == EINVAL) {
      ::close(std::exchange(space_fd, -1));
      return;
    }
    broken = true;
    throw IoError(context_message(where(), "cannot reserve " + std::to_string(ahead >> 10) +
                                               " KiB for the next writes in '" +
                                               out.temp_path().string() + "' (" +
                                               std::strerror(err) + ")"));
  }
  /// Bytes HDF5 may write for `n` more rows: the rows themselves, whatever the datasets' chunk
  /// caches hold dirty (at most their size each, create_dataset), and metadata. Uncompressed, so
  /// an upper bound.
  [[nodiscard]] std::uint64_t ahead_for_rows(Index n) const {
    const auto row = static_cast<std::uint64_t>(sizeof(double)) *
                         (1 + static_cast<std::uint64_t>(layout.dof) *
                                  static_cast<std::uint64_t>(layout_channel_count())) +
                     (layout.has_state ? sizeof(int) : 0);
    return static_cast<std::uint64_t>(n) * row + cache_bytes + kMetadataReserve;
  }
  [[nodiscard]] std::uint64_t layout_channel_count() const {
    std::uint64_t k = 0;
    for (Channel c : kAllChannels) k += layout.has_channel(c) ? 1 : 0;
    return k;
  }
  /// Gives back what reserve() holds past the end of a committed file.
  void trim_reserve() noexcept {
    if (space_fd < 0) return;
    struct stat st {};
    if (::fstat(space_fd, &st) == 0) static_cast<void>(::ftruncate(space_fd, st.st_size));
    ::close(std::exchange(space_fd, -1));
  }

  void close_log() {
    cache_bytes = 0;
    t_st = Stream{};
    for (auto& st : channel_st) st = Stream{};
    state_st = Stream{};
    state_ds.reset();
    for (auto& h : channel_ds) h.reset();
    t_ds.reset();
    group.reset();
    in_log = false;
    validator.reset();
  }
};

Hdf5Writer::Hdf5Writer(fs::path target, Hdf5WriteOptions options) {
  options.validate();
  QuietErrors quiet;
  impl_ = std::make_unique<Impl>(std::move(target), options);
  Impl& m = *impl_;
  if (const PluginFilter* f = plugin_filter(options.codec)) {
    if (!filter_available(f->id)) {
      throw ConfigError("file '" + m.out.target().string() + "': compression " + f->name + ": " +
                        missing_plugin(*f));
    }
  } else if (options.deflate_level > 0 &&
      (H5Zfilter_avail(H5Z_FILTER_DEFLATE) <= 0 ||
       (options.shuffle && H5Zfilter_avail(H5Z_FILTER_SHUFFLE) <= 0))) {
    throw IoError("file '" + m.out.target().string() +
                  "': this HDF5 library lacks the deflate/shuffle filter; use deflate_level = 0");
  }
  Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  // Strong close: H5Fclose in commit() really closes (and flushes) before the rename.
  if (!fapl.valid() || H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG) < 0) {
    m.io_fail("cannot prepare file access properties");
  }
  // Before HDF5 creates anything: a create that meets the limit fails inside the library too.
  m.check_size_limit(kMetadataReserve, kMetadataReserve);
  m.file = Handle(H5Fcreate(m.out.temp_path().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()),
                  H5Fclose);
  if (!m.file.valid()) {
    m.broken = true;
    throw IoError("file '" + m.out.target().string() + "': cannot create temporary file '" +
                  m.out.temp_path().string() + "' (" + hdf5_detail() + ")");
  }
  m.space_fd = ::open(m.out.temp_path().c_str(), O_WRONLY | O_CLOEXEC);
  m.reserve(kMetadataReserve);
  m.write_string_attr(m.file.get(), kFormatAttr, kFormatName);
  const std::int32_t version = kSchemaVersion;
  m.write_scalar_attr(m.file.get(), "schema_version", H5T_STD_I32LE, H5T_NATIVE_INT32, &version);
}

Hdf5Writer::~Hdf5Writer() {
  if (!impl_) return;
  QuietErrors quiet;
  impl_->close_log();
  impl_->file.reset();
  impl_.reset();
}

void Hdf5Writer::begin_log(const Metadata& meta, const Layout& layout, Index rows_hint) {
  QuietErrors quiet;
  Impl& m = *impl_;
  m.usable();
  if (m.in_log) {
    m.misuse("begin_log('" + meta.name + "') while log '" + m.meta.name +
             "' is open; call end_log first");
  }
  const Where w = m.where_for(meta.name);
  if (meta.name.empty()) throw Error(context_message(w, "HDF5 writer: log name is empty"));
  if (meta.name == "." || meta.name.find('/') != std::string::npos ||
      meta.name.find('\0') != std::string::npos) {
    throw Error(context_message(
        w, "HDF5 writer: log name is not a valid HDF5 group name (no '/', NUL or '.')"));
  }
  if (m.written.count(meta.name) != 0) {
    throw Error(
        context_message(w, "HDF5 writer: a log of this name was already written to this file"));
  }
  if (meta.schema_version != kSchemaVersion) {
    throw Error(context_message(
        w, "HDF5 writer: metadata schema_version is " + std::to_string(meta.schema_version) +
               "; this writer writes schema version " + std::to_string(kSchemaVersion)));
  }
  if (!std::isfinite(meta.nominal_rate_hz) || meta.nominal_rate_hz < 0.0) {
    throw Error(context_message(w, "HDF5 writer: nominal_rate_hz is " +
                                       std::to_string(meta.nominal_rate_hz) +
                                       ", expected a finite rate >= 0 Hz (0 = unknown)"));
  }
  for (const auto& entry : meta.extra) {
    const std::string& key = entry.first;
    const bool reserved =
        std::find_if(kKnownGroupAttrs.begin(), kKnownGroupAttrs.end(),
                     [&key](const char* k) { return key == k; }) != kKnownGroupAttrs.end();
    if (key.empty() || reserved || key.find('\0') != std::string::npos) {
      throw Error(context_message(w, "HDF5 writer: extra metadata key " + squote(key) +
                                         " is empty or collides with a format v1 attribute"));
    }
  }
  // Checked before anything is created: attribute strings are C strings in HDF5.
  auto check_no_nul = [&w](const std::string& key, const std::string& value) {
    if (value.find('\0') != std::string::npos) {
      throw Error(
          context_message(w, "HDF5 writer: metadata " + squote(key) +
                                 " contains a NUL character, which HDF5 strings cannot hold"));
    }
  };
  check_no_nul("robot", meta.robot);
  check_no_nul("source", meta.source);
  for (const auto& [key, value] : meta.extra) check_no_nul(key, value);
  validate_layout(layout, meta, w);

  m.meta = meta;
  m.layout = layout;
  m.in_log = true;
  m.rows = 0;
  m.chunk_rows = chunk_rows_for(m.options, rows_hint);
  m.validator.emplace(layout, ReadOptions{.allow_nan = true});
  m.reserve(kMetadataReserve);
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  if (!lcpl.valid() || H5Pset_char_encoding(lcpl.get(), H5T_CSET_UTF8) < 0)
    m.io_fail("cannot prepare the group");
  Handle gcpl(H5Pcreate(H5P_GROUP_CREATE), H5Pclose);
  if (!gcpl.valid() || H5Pset_obj_track_times(gcpl.get(), 0) < 0)
    m.io_fail("cannot prepare the group");
  m.group = Handle(
      H5Gcreate2(m.file.get(), meta.name.c_str(), lcpl.get(), gcpl.get(), H5P_DEFAULT), H5Gclose);
  if (!m.group.valid()) m.io_fail("cannot create the log group");

  const hid_t g = m.group.get();
  m.write_string_attr(g, "robot", meta.robot);
  const std::int32_t dof = layout.dof;
  m.write_scalar_attr(g, "dof", H5T_STD_I32LE, H5T_NATIVE_INT32, &dof);
  m.write_scalar_attr(g, "nominal_rate_hz", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE,
                      &meta.nominal_rate_hz);
  m.write_string_attr(g, "source", meta.source);
  const std::int32_t version = kSchemaVersion;
  m.write_scalar_attr(g, "schema_version", H5T_STD_I32LE, H5T_NATIVE_INT32, &version);
  for (const auto& [key, value] : meta.extra) m.write_string_attr(g, key, value);

  m.t_ds = m.create_dataset("t", H5T_IEEE_F64LE, 0);
  for (Channel c : kAllChannels) {
    if (!layout.has_channel(c)) continue;
    m.channel_ds[static_cast<size_t>(c)] =
        m.create_dataset(std::string(channel_name(c)).c_str(), H5T_IEEE_F64LE, layout.dof);
  }
  if (layout.has_state) m.state_ds = m.create_dataset("state", H5T_STD_I32LE, 0);
}

void Hdf5Writer::Impl::check_block(const SampleBlock& block) {
  Impl& m = *this;
  m.usable();
  if (!m.in_log) m.misuse("append() without begin_log()");
  const Index n = block.rows();
  const int dof = m.layout.dof;
  for (Channel c : kAllChannels) {
    const auto& mat = block[c];
    const std::string name(channel_name(c));
    if (m.layout.has_channel(c) && (mat.rows() != n || mat.cols() != dof)) {
      m.misuse("append: " + name + " is " + std::to_string(mat.rows()) + "x" +
               std::to_string(mat.cols()) + ", expected " + std::to_string(n) + "x" +
               std::to_string(dof) + " (rows of t x dof)");
    }
    if (!m.layout.has_channel(c) && mat.rows() != 0) {
      m.misuse("append: block has " + name + " data but the log's layout has no " + name);
    }
  }
  if (m.layout.has_state && block.state.size() != n) {
    m.misuse("append: state has " + std::to_string(block.state.size()) + " rows, expected " +
             std::to_string(n));
  }
  if (!m.layout.has_state && block.state.size() != 0) {
    m.misuse("append: block has state data but the log's layout has no state");
  }
  if (n == 0) return;
  // Refusing here keeps the writer from producing files its own reader rejects; NaN stays
  // allowed because readers accept it on request.
  try {
    m.validator->check(block, m.where(), m.rows);
  } catch (...) {
    m.broken = true;
    throw;
  }
  if (m.rows == 0) m.t_first = block.t[0];
}

void Hdf5Writer::append(const SampleBlock& block) {
  QuietErrors quiet;
  Impl& m = *impl_;
  m.check_block(block);
  const Index n = block.rows();
  if (n == 0) return;
  const int dof = m.layout.dof;
  // The disk space for the block first (Impl::reserve); one write per dataset, so the file's
  // bytes do not depend on the reservation.
  m.reserve(m.ahead_for_rows(n));
  if (writer_encodes(m.options)) {
    m.append_encoding(m.t_ds.get(), m.t_st, "t", block.t.data(), n, 0, sizeof(double));
    for (Channel c : kAllChannels) {
      if (!m.layout.has_channel(c)) continue;
      const auto k = static_cast<size_t>(c);
      m.append_encoding(m.channel_ds[k].get(), m.channel_st[k],
                        std::string(channel_name(c)).c_str(), block[c].data(), n, dof,
                        sizeof(double));
    }
    if (m.layout.has_state) {
      m.append_encoding(m.state_ds.get(), m.state_st, "state", block.state.data(), n, 0,
                        sizeof(std::int32_t));
    }
  } else {
    m.append_rows(m.t_ds.get(), "t", H5T_NATIVE_DOUBLE, block.t.data(), n, 0);
    for (Channel c : kAllChannels) {
      if (!m.layout.has_channel(c)) continue;
      m.append_rows(m.channel_ds[static_cast<size_t>(c)].get(),
                    std::string(channel_name(c)).c_str(), H5T_NATIVE_DOUBLE, block[c].data(), n,
                    dof);
    }
    if (m.layout.has_state)
      m.append_rows(m.state_ds.get(), "state", H5T_NATIVE_INT, block.state.data(), n, 0);
  }
  m.rows += n;
}

void Hdf5Writer::end_log(std::span<const Label> labels) {
  QuietErrors quiet;
  Impl& m = *impl_;
  m.usable();
  if (!m.in_log) m.misuse("end_log() without begin_log()");
  if (m.rows == 0) m.misuse("end_log: the log has no samples; append at least one");
  validate_labels(labels, m.t_first, m.validator->last_t(), m.layout.dof, m.where());

  m.reserve(kMetadataReserve + labels.size() * 32);
  m.flush_tails();
  write_labels(m.group.get(), labels, [&m](const std::string& what) { m.io_fail(what); });
  m.written.insert(m.meta.name);
  m.close_log();
}

void Hdf5Writer::write_encoded(const Hdf5EncodedLog& encoded) {
  const Hdf5EncodedLog::Data& d = *encoded.d_;
  const JointLog& log = d.log;
  const Hdf5WriteOptions& o = impl_->options;
  if (!d.encoded || !writer_encodes(o)) {  // plugin codecs: HDF5 filters on this thread
    begin_log(log.meta, log.layout, log.samples.rows());
    append(log.samples);
    end_log(log.labels);
    return;
  }
  if (d.options.chunk_rows != o.chunk_rows || d.options.deflate_level != o.deflate_level ||
      d.options.shuffle != o.shuffle) {
    impl_->misuse("write_encoded: log '" + log.meta.name + "' was encoded as " +
                  hdf5_compression_name(d.options) + " with " +
                  std::to_string(d.options.chunk_rows) + "-row chunks, this writer writes " +
                  hdf5_compression_name(o) + " with " + std::to_string(o.chunk_rows));
  }
  const Index n = log.samples.rows();
  begin_log(log.meta, log.layout, n);
  QuietErrors quiet;
  Impl& m = *impl_;
  m.check_block(log.samples);
  if (n > 0) {
    // The order of begin_log + append + end_log: each dataset's whole chunks, then (end_log) the
    // partial ones, so the file is the same as theirs.
    m.reserve(m.ahead_for_rows(n));
    auto put = [&m, n](hid_t ds, Impl::Stream& st, const char* name, int cols,
                       const DatasetChunks& chunks) {
      m.set_extent(ds, name, m.rows + n, cols);
      for (const Chunk& c : chunks.whole) m.write_chunk(ds, name, st, c);
      st.ready_tail = chunks.tail ? &*chunks.tail : nullptr;
    };
    put(m.t_ds.get(), m.t_st, "t", 0, d.t);
    for (Channel c : kAllChannels) {
      if (!m.layout.has_channel(c)) continue;
      const auto k = static_cast<size_t>(c);
      put(m.channel_ds[k].get(), m.channel_st[k], std::string(channel_name(c)).c_str(),
          m.layout.dof, d.channels[k]);
    }
    if (m.layout.has_state) put(m.state_ds.get(), m.state_st, "state", 0, d.state);
    m.rows += n;
  }
  end_log(log.labels);
}

void Hdf5Writer::commit() {
  QuietErrors quiet;
  Impl& m = *impl_;
  m.usable();
  if (m.in_log) m.misuse("commit() while log '" + m.meta.name + "' is open; call end_log first");
  if (m.written.empty())
    m.misuse("commit() with no log written; a dataset file needs at least one log");
  m.reserve(kMetadataReserve);
  if (H5Fflush(m.file.get(), H5F_SCOPE_GLOBAL) < 0) m.io_fail("cannot flush the file");
  if (m.file.close() < 0) m.io_fail("cannot close the file");
  m.trim_reserve();
  m.out.commit();
  m.committed = true;
}

void write_hdf5(const fs::path& target, std::span<const JointLog> logs,
                const Hdf5WriteOptions& options) {
  Hdf5Writer writer(target, options);
  for (const JointLog& log : logs) {
    writer.begin_log(log.meta, log.layout, log.samples.rows());
    writer.append(log.samples);
    writer.end_log(log.labels);
  }
  writer.commit();
}

}  // namespace dteach::log
