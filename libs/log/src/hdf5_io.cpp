// HDF5 format v1 back-end (docs/formats.md), on the HDF5 C API.
//
// Every entry point silences HDF5's automatic error-stack printing for its duration and turns a
// failed HDF5 call into one dteach exception line; the innermost HDF5 error description is kept
// in parentheses because it is usually the only precise hint ("truncated file: eof = ...").
#include <hdf5.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "dteach/core/atomic_file.hpp"
#include "dteach/log/io.hpp"
#include "internal.hpp"

namespace dteach::log {

namespace fs = std::filesystem;

namespace {

static_assert(sizeof(int) == 4, "Eigen::VectorXi state codes are read as H5T_NATIVE_INT (int32)");

constexpr const char* kFormatAttr = "dteach_format";
constexpr Index kMaxChunkRows = Index{1} << 20;
constexpr const char* kFormatName = "dteach-log";
constexpr std::array<const char*, 5> kKnownGroupAttrs = {"robot", "dof", "nominal_rate_hz",
                                                         "source", "schema_version"};
// HDF5's default per-dataset chunk cache. A chunk that does not fit is decoded again on every
// partial access, i.e. once per block instead of once per chunk, so larger caches are requested.
constexpr std::size_t kDefaultChunkCache = std::size_t{1} << 20;
// Above this a chunk is not worth caching: memory must stay bounded whatever the file says.
constexpr std::size_t kMaxChunkCache = std::size_t{256} << 20;
// HDF5 decodes a whole chunk to read any row of it, so a chunk's decoded size is memory the read
// needs whatever the block size: a file of a few MB can hold one deflate chunk of GBs. 128 MiB
// holds the largest chunk our writer makes (kMaxChunkRows rows of kMaxJoints doubles).
constexpr std::size_t kMaxChunkBytes = static_cast<std::size_t>(kMaxChunkRows) * kMaxJoints * 8;
static_assert(kMaxChunkBytes == std::size_t{128} << 20);
// Labels are held in memory with the header; beyond this many a file is not a log's annotation but an attack or a
// corruption (a 1 kHz log of 10 h has 36 M samples; a label spans many of them).
constexpr hsize_t kMaxLabels = hsize_t{1} << 22;
// zlib's deflate cannot compress by more than about 1032:1, so a labels dataset that would decode
// to more than this many times its stored bytes is not what its extent says it is.
constexpr hsize_t kMaxDecodeRatio = 1100;
// Labels are read in slices of this many, so their raw copy stays small.
constexpr hsize_t kLabelSlice = hsize_t{1} << 16;
// Room the writer keeps on disk for HDF5's metadata (object headers, chunk indexes, superblock)
// beyond what the rows need; see Impl::reserve.
constexpr std::uint64_t kMetadataReserve = std::uint64_t{2} << 20;

// ------------------------------------------------------------------ handles and errors

/// Owns one hid_t and closes it with the matching H5?close.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() noexcept = default;
  Handle(hid_t id, Closer closer) noexcept : id_(id), closer_(closer) {}
  Handle(Handle&& o) noexcept : id_(std::exchange(o.id_, H5I_INVALID_HID)), closer_(o.closer_) {}
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = std::exchange(o.id_, H5I_INVALID_HID);
      closer_ = o.closer_;
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() { reset(); }

  void reset() noexcept { static_cast<void>(close()); }
  /// Closes now and returns the close status (H5Fclose flushes, so its result matters).
  herr_t close() noexcept {
    herr_t status = 0;
    if (id_ >= 0 && closer_ != nullptr) status = closer_(id_);
    id_ = H5I_INVALID_HID;
    return status;
  }
  [[nodiscard]] hid_t get() const noexcept { return id_; }
  [[nodiscard]] bool valid() const noexcept { return id_ >= 0; }

 private:
  hid_t id_ = H5I_INVALID_HID;
  Closer closer_ = nullptr;
};

/// Turns off HDF5's automatic error printing while alive and restores the previous handler, so
/// an embedding application keeps its own HDF5 error policy outside dteach calls.
class QuietErrors {
 public:
  QuietErrors() noexcept {
    if (H5Eget_auto2(H5E_DEFAULT, &func_, &data_) < 0) {
      func_ = nullptr;
      data_ = nullptr;
    }
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietErrors() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
  QuietErrors(const QuietErrors&) = delete;
  QuietErrors& operator=(const QuietErrors&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

/// The innermost description on the current HDF5 error stack, on one line; clears the stack.
std::string hdf5_detail() {
  std::string deepest;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_DOWNWARD,
      [](unsigned, const H5E_error2_t* err, void* data) -> herr_t {
        if (err != nullptr && err->desc != nullptr && err->desc[0] != '\0') {
          *static_cast<std::string*>(data) = err->desc;
        }
        return 0;
      },
      &deepest);
  H5Eclear2(H5E_DEFAULT);
  std::replace(deepest.begin(), deepest.end(), '\n', ' ');
  std::replace(deepest.begin(), deepest.end(), '\r', ' ');
  // The file driver's description of a failed system call is a dump of its arguments; the
  // system's own message ("No space left on device") is what the user needs.
  constexpr std::string_view kSys = "error message = '";
  if (const auto at = deepest.find(kSys); at != std::string::npos) {
    const auto from = at + kSys.size();
    const auto to = deepest.find('\'', from);
    if (to != std::string::npos) {
      const bool write = deepest.rfind("file write failed", 0) == 0;
      return std::string(write ? "write failed: " : "") + deepest.substr(from, to - from);
    }
  }
  return deepest.empty() ? std::string("no detail from the HDF5 library") : deepest;
}

[[noreturn]] void input_fail(const Where& where, const std::string& what) {
  throw InputError(context_message(where, what));
}

/// Names from the file (groups, datasets, attributes) quoted for a one-line message.
std::string squote(const std::string& s) { return "'" + display_value(s) + "'"; }

std::string shape_str(const std::vector<hsize_t>& dims) {
  std::string out = "(";
  for (size_t i = 0; i < dims.size(); ++i) {
    if (i > 0) out += ", ";
    out += std::to_string(dims[i]);
  }
  return out + ")";
}

std::string class_name(H5T_class_t cls) {
  switch (cls) {
    case H5T_INTEGER:
      return "an integer";
    case H5T_FLOAT:
      return "a floating-point";
    case H5T_STRING:
      return "a string";
    case H5T_COMPOUND:
      return "a compound";
    case H5T_ENUM:
      return "an enum";
    case H5T_ARRAY:
      return "an array";
    case H5T_VLEN:
      return "a variable-length sequence";
    case H5T_OPAQUE:
      return "an opaque";
    case H5T_BITFIELD:
      return "a bitfield";
    case H5T_REFERENCE:
      return "a reference";
    case H5T_TIME:
      return "a time";
    default:
      return "an unknown";
  }
}

/// Reads a string attribute or dataset type into std::string, fixed- or variable-length.
/// `read` performs the H5Aread/H5Dread with the given memory type and buffer.
template <class ReadFn>
std::optional<std::string> read_string_value(hid_t file_type, ReadFn&& read) {
  if (H5Tis_variable_str(file_type) > 0) {
    Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
    if (!mem.valid() || H5Tset_size(mem.get(), H5T_VARIABLE) < 0 ||
        H5Tset_cset(mem.get(), H5Tget_cset(file_type)) < 0) {
      return std::nullopt;
    }
    char* p = nullptr;
    if (read(mem.get(), static_cast<void*>(&p)) < 0) return std::nullopt;
    std::string out = p != nullptr ? std::string(p) : std::string();
    if (p != nullptr) H5free_memory(p);
    return out;
  }
  const size_t size = H5Tget_size(file_type);
  if (size == 0) return std::nullopt;
  Handle mem(H5Tcopy(file_type), H5Tclose);
  if (!mem.valid()) return std::nullopt;
  std::string buf(size, '\0');
  if (read(mem.get(), static_cast<void*>(buf.data())) < 0) return std::nullopt;
  // Null-terminated and null-padded strings end at the first NUL; space-padded ones are trimmed.
  buf.resize(std::min(buf.find('\0'), buf.size()));
  if (H5Tget_strpad(file_type) == H5T_STR_SPACEPAD) {
    buf.erase(buf.find_last_not_of(' ') + 1);
  }
  return buf;
}

// ------------------------------------------------------------------ reading helpers

Handle open_file_readonly(const fs::path& file, const Where& where) {
  std::error_code ec;
  if (!fs::exists(file, ec)) input_fail(where, "does not exist");
  if (!fs::is_regular_file(file, ec)) input_fail(where, "not a regular file");
  {
    std::ifstream probe(file, std::ios::binary);
    if (!probe) throw IoError(context_message(where, "cannot open for reading"));
  }
  const hid_t id = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (id < 0) input_fail(where, "not an HDF5 file or truncated (" + hdf5_detail() + ")");
  return {id, H5Fclose};
}

/// Names of the top-level groups reached by hard links (soft and external links would list a
/// log twice or reach into other files), in name order.
std::vector<std::string> root_group_names(hid_t file, const Where& where) {
  std::vector<std::string> names;
  hsize_t idx = 0;
  const herr_t status = H5Literate(
      file, H5_INDEX_NAME, H5_ITER_INC, &idx,
      [](hid_t group, const char* name, const H5L_info_t* info, void* data) -> herr_t {
        if (info->type != H5L_TYPE_HARD) return 0;
        Handle obj(H5Oopen(group, name, H5P_DEFAULT), H5Oclose);
        if (obj.valid() && H5Iget_type(obj.get()) == H5I_GROUP) {
          static_cast<std::vector<std::string>*>(data)->emplace_back(name);
        }
        return 0;
      },
      &names);
  if (status < 0) input_fail(where, "cannot list the root group (" + hdf5_detail() + ")");
  std::sort(names.begin(), names.end());
  return names;
}

std::vector<std::string> attribute_names(hid_t obj, const Where& where) {
  std::vector<std::string> names;
  hsize_t idx = 0;
  const herr_t status = H5Aiterate2(
      obj, H5_INDEX_NAME, H5_ITER_INC, &idx,
      [](hid_t, const char* name, const H5A_info_t*, void* data) -> herr_t {
        static_cast<std::vector<std::string>*>(data)->emplace_back(name);
        return 0;
      },
      &names);
  if (status < 0) input_fail(where, "cannot list attributes (" + hdf5_detail() + ")");
  return names;
}

/// An open attribute with its type class and element count.
struct Attr {
  Handle attr;
  Handle type;
  H5T_class_t cls = H5T_NO_CLASS;
  hssize_t points = 0;
  std::string name;
  std::string owner;  ///< "group" or "root group", for messages
};

Attr open_attr(hid_t obj, const std::string& name, const std::string& owner, const Where& where) {
  Attr a;
  a.name = name;
  a.owner = owner;
  a.attr = Handle(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose);
  if (!a.attr.valid()) {
    input_fail(where,
               "cannot open " + owner + " attribute " + squote(name) + " (" + hdf5_detail() + ")");
  }
  a.type = Handle(H5Aget_type(a.attr.get()), H5Tclose);
  Handle space(H5Aget_space(a.attr.get()), H5Sclose);
  if (!a.type.valid() || !space.valid()) {
    input_fail(where, "cannot inspect " + owner + " attribute " + squote(name) + " (" +
                          hdf5_detail() + ")");
  }
  a.cls = H5Tget_class(a.type.get());
  a.points = H5Sget_simple_extent_npoints(space.get());
  return a;
}

std::string attr_label(const Attr& a) { return a.owner + " attribute " + squote(a.name); }

std::optional<std::string> try_read_string(const Attr& a) {
  if (a.cls != H5T_STRING || a.points != 1) return std::nullopt;
  return read_string_value(a.type.get(),
                           [&a](hid_t mem, void* buf) { return H5Aread(a.attr.get(), mem, buf); });
}

std::string read_string_attr(const Attr& a, const Where& where) {
  if (a.cls != H5T_STRING) {
    input_fail(where, attr_label(a) + " is " + class_name(a.cls) + " value, expected a string");
  }
  if (a.points != 1) {
    input_fail(where, attr_label(a) + " has " + std::to_string(a.points) +
                          " elements, expected a scalar string");
  }
  auto s = try_read_string(a);
  if (!s) input_fail(where, "cannot read " + attr_label(a) + " (" + hdf5_detail() + ")");
  return *s;
}

long long read_integer_attr(const Attr& a, const Where& where) {
  if (a.cls != H5T_INTEGER) {
    input_fail(where, attr_label(a) + " is " + class_name(a.cls) + " value, expected an integer");
  }
  if (a.points != 1) {
    input_fail(where, attr_label(a) + " has " + std::to_string(a.points) +
                          " elements, expected a scalar integer");
  }
  long long v = 0;
  if (H5Aread(a.attr.get(), H5T_NATIVE_LLONG, &v) < 0) {
    input_fail(where, "cannot read " + attr_label(a) + " (" + hdf5_detail() + ")");
  }
  return v;
}

double read_number_attr(const Attr& a, const Where& where) {
  if (a.cls != H5T_FLOAT && a.cls != H5T_INTEGER) {
    input_fail(where, attr_label(a) + " is " + class_name(a.cls) + " value, expected a number");
  }
  if (a.points != 1) {
    input_fail(where, attr_label(a) + " has " + std::to_string(a.points) +
                          " elements, expected a scalar number");
  }
  double v = 0.0;
  if (H5Aread(a.attr.get(), H5T_NATIVE_DOUBLE, &v) < 0) {
    input_fail(where, "cannot read " + attr_label(a) + " (" + hdf5_detail() + ")");
  }
  return v;
}

void check_schema_version(long long v, const std::string& owner, const Where& where) {
  if (v < 1 || v > kSchemaVersion) {
    input_fail(where, owner + " attribute 'schema_version' is " + std::to_string(v) +
                          "; this reader supports schema version " +
                          std::to_string(kSchemaVersion));
  }
}

/// Root attributes are optional (files written by h5py skip them) but must not contradict.
void check_root_attributes(hid_t file, const Where& where) {
  for (const auto& name : attribute_names(file, where)) {
    if (name == kFormatAttr) {
      const Attr a = open_attr(file, name, "root group", where);
      const std::string v = read_string_attr(a, where);
      if (v != kFormatName) {
        input_fail(where, "root group attribute 'dteach_format' is " + squote(v) + ", expected " +
                              squote(kFormatName));
      }
    } else if (name == "schema_version") {
      check_schema_version(read_integer_attr(open_attr(file, name, "root group", where), where),
                           "root group", where);
    }
  }
}

/// An open dataset with its file dataspace (reused for hyperslab selections) and shape.
struct Dataset {
  std::string name;
  Handle ds;
  Handle space;
  Handle type;
  H5T_class_t cls = H5T_NO_CLASS;
  std::vector<hsize_t> dims;
};

std::optional<Dataset> open_dataset(hid_t group, const std::string& name, const Where& where) {
  const htri_t exists = H5Lexists(group, name.c_str(), H5P_DEFAULT);
  if (exists < 0)
    input_fail(where, "cannot look up dataset " + squote(name) + " (" + hdf5_detail() + ")");
  if (exists == 0) return std::nullopt;
  {
    Handle obj(H5Oopen(group, name.c_str(), H5P_DEFAULT), H5Oclose);
    if (!obj.valid()) input_fail(where, "cannot open " + squote(name) + " (" + hdf5_detail() + ")");
    if (H5Iget_type(obj.get()) != H5I_DATASET) {
      input_fail(where, squote(name) + " is not a dataset");
    }
  }
  Dataset d;
  d.name = name;
  d.ds = Handle(H5Dopen2(group, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d.ds.valid())
    input_fail(where, "cannot open dataset " + squote(name) + " (" + hdf5_detail() + ")");
  d.type = Handle(H5Dget_type(d.ds.get()), H5Tclose);
  d.space = Handle(H5Dget_space(d.ds.get()), H5Sclose);
  if (!d.type.valid() || !d.space.valid()) {
    input_fail(where, "cannot inspect dataset " + squote(name) + " (" + hdf5_detail() + ")");
  }
  d.cls = H5Tget_class(d.type.get());
  const int rank = H5Sget_simple_extent_ndims(d.space.get());
  if (rank < 0)
    input_fail(where, "cannot inspect dataset " + squote(name) + " (" + hdf5_detail() + ")");
  d.dims.assign(static_cast<size_t>(rank), 0);
  if (rank > 0) H5Sget_simple_extent_dims(d.space.get(), d.dims.data(), nullptr);

  // Enlarge the chunk cache to hold a whole chunk so block boundaries inside a chunk do not
  // inflate it again for every block (measured: 65536-row chunks read in 100-row blocks took
  // 270x longer with the default 1 MiB cache). The cache is fixed when the dataset is first
  // opened, so the dataset is closed and reopened with the larger one.
  Handle dcpl(H5Dget_create_plist(d.ds.get()), H5Pclose);
  if (dcpl.valid() && H5Pget_layout(dcpl.get()) == H5D_CHUNKED) {
    std::array<hsize_t, H5S_MAX_RANK> chunk{};
    const int crank = H5Pget_chunk(dcpl.get(), H5S_MAX_RANK, chunk.data());
    // Saturating: chunk dimensions come from the file.
    size_t bytes = H5Tget_size(d.type.get());
    std::string chunk_shape;
    for (int i = 0; i < crank; ++i) {
      const auto c = static_cast<size_t>(chunk[static_cast<size_t>(i)]);
      bytes = c != 0 && bytes > std::numeric_limits<size_t>::max() / c
                  ? std::numeric_limits<size_t>::max()
                  : bytes * c;
      chunk_shape += (i > 0 ? " x " : "") + std::to_string(c);
    }
    if (bytes > kMaxChunkBytes) {
      input_fail(where, "dataset " + squote(name) + " is stored in chunks of " + chunk_shape +
                            " elements (" + std::to_string(bytes >> 20) +
                            " MiB decoded), above the " + std::to_string(kMaxChunkBytes >> 20) +
                            " MiB per chunk this reader decodes; rewrite it with smaller chunks "
                            "(e.g. h5repack -l CHUNK=65536x7)");
    }
    Handle dapl(H5Pcreate(H5P_DATASET_ACCESS), H5Pclose);
    if (crank > 0 && bytes > kDefaultChunkCache / 2 && bytes <= kMaxChunkCache / 2 &&
        dapl.valid() &&
        H5Pset_chunk_cache(dapl.get(), H5D_CHUNK_CACHE_NSLOTS_DEFAULT, 2 * bytes, 1.0) >= 0) {
      d.ds.reset();
      d.ds = Handle(H5Dopen2(group, name.c_str(), dapl.get()), H5Dclose);
      if (!d.ds.valid()) {
        input_fail(where, "cannot open dataset " + squote(name) + " (" + hdf5_detail() + ")");
      }
    }
  }
  H5Eclear2(H5E_DEFAULT);
  return d;
}

/// Reads rows [first, first + rows) of a 1-D (cols == 0) or 2-D dataset into `buf`.
void read_rows(Dataset& d, hid_t mem_type, void* buf, Index first, Index rows, int cols,
               const Where& where) {
  const std::array<hsize_t, 2> start = {static_cast<hsize_t>(first), 0};
  const std::array<hsize_t, 2> count = {static_cast<hsize_t>(rows), static_cast<hsize_t>(cols)};
  const int rank = cols > 0 ? 2 : 1;
  auto fail = [&]() {
    input_fail(where, "dataset " + squote(d.name) + ", rows " + std::to_string(first) + ".." +
                          std::to_string(first + rows - 1) + ": cannot read (" + hdf5_detail() +
                          ")");
  };
  if (H5Sselect_hyperslab(d.space.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(),
                          nullptr) < 0)
    fail();
  Handle mem(H5Screate_simple(rank, count.data(), nullptr), H5Sclose);
  if (!mem.valid()) fail();
  if (H5Dread(d.ds.get(), mem_type, mem.get(), d.space.get(), H5P_DEFAULT, buf) < 0) fail();
}

/// The labels compound as read into memory: HDF5 converts members by name, so member order and
/// integer/float widths in the file do not matter. 64-bit integers keep out-of-range codes
/// visible instead of letting the conversion saturate them.
struct RawLabel {
  std::int64_t kind;
  double t_start;
  double t_end;
  std::int64_t joint;
};

std::vector<Label> read_labels(Dataset& d, int dof, const Where& where) {
  const std::string what = "dataset 'labels'";
  if (d.cls != H5T_COMPOUND) {
    input_fail(where, what + " has " + class_name(d.cls) +
                          " type, expected a compound with members kind, t_start, t_end, joint");
  }
  if (d.dims.size() != 1) {
    input_fail(where, what + " has shape " + shape_str(d.dims) + ", expected (number of labels)");
  }
  struct Member {
    const char* name;
    H5T_class_t cls;
    size_t offset;
    hid_t mem_type;
  };
  const std::array<Member, 4> members = {{
      {"kind", H5T_INTEGER, offsetof(RawLabel, kind), H5T_NATIVE_INT64},
      {"t_start", H5T_FLOAT, offsetof(RawLabel, t_start), H5T_NATIVE_DOUBLE},
      {"t_end", H5T_FLOAT, offsetof(RawLabel, t_end), H5T_NATIVE_DOUBLE},
      {"joint", H5T_INTEGER, offsetof(RawLabel, joint), H5T_NATIVE_INT64},
  }};
  Handle mem(H5Tcreate(H5T_COMPOUND, sizeof(RawLabel)), H5Tclose);
  if (!mem.valid())
    input_fail(where, "cannot build the labels memory type (" + hdf5_detail() + ")");
  for (const auto& m : members) {
    const int idx = H5Tget_member_index(d.type.get(), m.name);
    if (idx < 0) {
      H5Eclear2(H5E_DEFAULT);
      input_fail(where, what + " has no member " + squote(m.name) +
                            " (required members: kind, t_start, t_end, joint)");
    }
    const H5T_class_t cls = H5Tget_member_class(d.type.get(), static_cast<unsigned>(idx));
    if (cls != m.cls) {
      input_fail(where, what + " member " + squote(m.name) + " is " + class_name(cls) +
                            ", expected " + class_name(m.cls));
    }
    if (H5Tinsert(mem.get(), m.name, m.offset, m.mem_type) < 0) {
      input_fail(where, "cannot build the labels memory type (" + hdf5_detail() + ")");
    }
  }
  // The extent comes from the file: check it against a sane count and against the bytes the
  // dataset really stores before anything is allocated for it.
  const hsize_t count = d.dims[0];
  if (count > kMaxLabels) {
    input_fail(where, what + " has " + std::to_string(count) + " labels, more than the " +
                          std::to_string(kMaxLabels) + " a log may carry");
  }
  const hsize_t stored = H5Dget_storage_size(d.ds.get());
  const hsize_t decoded = count * H5Tget_size(d.type.get());
  if (decoded / kMaxDecodeRatio > stored) {
    input_fail(where, what + " declares " + std::to_string(count) + " labels (" +
                          std::to_string(decoded) + " bytes) but stores " +
                          std::to_string(stored) + " bytes: the file is corrupt or truncated");
  }
  std::vector<Label> labels;
  labels.reserve(static_cast<size_t>(count));
  std::vector<RawLabel> raw;
  constexpr auto kIntMin = std::numeric_limits<std::int32_t>::min();
  constexpr auto kIntMax = std::numeric_limits<std::int32_t>::max();
  for (hsize_t i = 0; i < count; ++i) {
    const hsize_t slot = i % kLabelSlice;
    if (slot == 0) {
      const hsize_t first = i;
      const hsize_t n = std::min(kLabelSlice, count - first);
      raw.resize(static_cast<size_t>(n));
      Handle mspace(H5Screate_simple(1, &n, nullptr), H5Sclose);
      if (!mspace.valid() ||
          H5Sselect_hyperslab(d.space.get(), H5S_SELECT_SET, &first, nullptr, &n, nullptr) < 0 ||
          H5Dread(d.ds.get(), mem.get(), mspace.get(), d.space.get(), H5P_DEFAULT, raw.data()) <
              0) {
        input_fail(where, "cannot read " + what + " (" + hdf5_detail() + ")");
      }
    }
    const RawLabel& r = raw[static_cast<size_t>(slot)];
    Where w = where;
    w.column = "labels";
    // Codes beyond int32 cannot be carried by LabelKind; validate_labels reports the rest.
    if (r.kind < kIntMin || r.kind > kIntMax) {
      input_fail(w, "label " + std::to_string(i + 1) + ": unknown label kind code " +
                        std::to_string(r.kind));
    }
    if (r.joint < kIntMin || r.joint > kIntMax) {
      input_fail(w, "label " + std::to_string(i + 1) + ": joint " + std::to_string(r.joint) +
                        " is outside 1.." + std::to_string(dof) + " (or 0 = none)");
    }
    Label l;
    l.kind = static_cast<LabelKind>(static_cast<std::int32_t>(r.kind));
    l.t_start = r.t_start;
    l.t_end = r.t_end;
    l.joint = static_cast<int>(r.joint);
    labels.push_back(l);
  }
  return labels;
}

// ------------------------------------------------------------------ reader

class Hdf5LogReader final : public LogReader {
 public:
  Hdf5LogReader(const LogRef& ref, const ReadOptions& options) : where_(detail::where_of(ref)) {
    QuietErrors quiet;
    header_.ref = ref;
    if (ref.log.empty()) input_fail(where_, "log name is empty");
    if (ref.log.find('/') != std::string::npos) {
      input_fail(where_, "log name contains '/'; logs are top-level groups");
    }
    file_ = open_file_readonly(ref.file, where_);
    check_root_attributes(file_.get(), where_);

    const htri_t exists = H5Lexists(file_.get(), ref.log.c_str(), H5P_DEFAULT);
    Handle group;
    if (exists > 0) group = Handle(H5Gopen2(file_.get(), ref.log.c_str(), H5P_DEFAULT), H5Gclose);
    if (!group.valid()) {
      H5Eclear2(H5E_DEFAULT);
      std::string have;
      for (const auto& n : root_group_names(file_.get(), where_))
        have += (have.empty() ? "" : ", ") + n;
      input_fail(where_, "no log group of that name in the file (log groups: " +
                             (have.empty() ? std::string("none") : have) + ")");
    }
    header_.meta = read_metadata(group.get());
    header_.meta.name = ref.log;
    read_datasets(group.get());

    Layout& layout = header_.layout;
    validate_layout(layout, header_.meta, where_);
    if (header_.meta.dof == 0) header_.meta.dof = layout.dof;

    // Only the ends of t are read here: labels are checked against them before any block.
    auto read_t = [this](Index row) {
      double v = 0.0;
      read_rows(t_, H5T_NATIVE_DOUBLE, &v, row, 1, 0, where_);
      if (!std::isfinite(v)) {
        Where w = where_;
        w.row = static_cast<long long>(row);
        w.column = "t";
        input_fail(w, "timestamp is not finite");
      }
      return v;
    };
    header_.t_first = read_t(0);
    header_.t_last = read_t(header_.samples - 1);
    if (labels_) {
      header_.labels = read_labels(*labels_, layout.dof, where_);
      labels_.reset();
    }
    validate_labels(header_.labels, header_.t_first, header_.t_last, layout.dof, where_);
    validator_.emplace(layout, options);
  }

  ~Hdf5LogReader() override {
    // Close inside the guard: member destructors would run after it is gone.
    QuietErrors quiet;
    t_ = Dataset{};
    for (auto& c : channels_) c.reset();
    state_.reset();
    labels_.reset();
    file_.reset();
  }
  Hdf5LogReader(const Hdf5LogReader&) = delete;
  Hdf5LogReader& operator=(const Hdf5LogReader&) = delete;

  [[nodiscard]] const LogHeader& header() const noexcept override { return header_; }
  [[nodiscard]] long long non_finite_count() const noexcept override {
    return validator_->non_finite_count();
  }

  bool next(SampleBlock& block, Index max_rows) override {
    QuietErrors quiet;
    if (failed_) input_fail(where_, "reading cannot continue after an earlier error");
    if (max_rows < 1) {
      throw ConfigError("LogReader::next: max_rows = " + std::to_string(max_rows) +
                        ", must be >= 1");
    }
    const Layout& layout = header_.layout;
    const Index rows = std::min(max_rows, header_.samples - pos_);
    block.first = pos_;
    block.resize(layout, rows);
    if (rows == 0) return false;
    // Stays set if anything below throws: a half-read block must not be continued silently.
    failed_ = true;
    read_rows(t_, H5T_NATIVE_DOUBLE, block.t.data(), pos_, rows, 0, where_);
    for (Channel c : kAllChannels) {
      if (!layout.has_channel(c)) continue;
      read_rows(*channels_[static_cast<size_t>(c)], H5T_NATIVE_DOUBLE, block[c].data(), pos_, rows,
                layout.dof, where_);
    }
    if (layout.has_state) {
      read_rows(*state_, H5T_NATIVE_INT, block.state.data(), pos_, rows, 0, where_);
    }
    validator_->check(block, where_, pos_);
    pos_ += rows;
    failed_ = false;
    return true;
  }

 private:
  Metadata read_metadata(hid_t group) {
    Metadata meta;
    const auto names = attribute_names(group, where_);
    // schema_version first: a newer file should fail with the version message, not a symptom.
    if (std::find(names.begin(), names.end(), "schema_version") != names.end()) {
      const long long v =
          read_integer_attr(open_attr(group, "schema_version", "group", where_), where_);
      check_schema_version(v, "group", where_);
      meta.schema_version = static_cast<int>(v);
    } else {
      meta.schema_version = 1;
    }
    for (const auto& name : names) {
      if (name == "schema_version") continue;
      const Attr a = open_attr(group, name, "group", where_);
      if (name == "robot") {
        meta.robot = read_string_attr(a, where_);
      } else if (name == "source") {
        meta.source = read_string_attr(a, where_);
      } else if (name == "dof") {
        const long long v = read_integer_attr(a, where_);
        if (v < 0 || v > kMaxJoints) {
          input_fail(where_, "group attribute 'dof' is " + std::to_string(v) +
                                 ", expected a joint count 1.." + std::to_string(kMaxJoints) +
                                 " (0 = unknown)");
        }
        meta.dof = static_cast<int>(v);
      } else if (name == "nominal_rate_hz") {
        const double v = read_number_attr(a, where_);
        if (!std::isfinite(v) || v < 0.0) {
          input_fail(where_, "group attribute 'nominal_rate_hz' is " + std::to_string(v) +
                                 ", expected a finite rate >= 0 Hz (0 = unknown)");
        }
        meta.nominal_rate_hz = v;
      } else if (auto s = try_read_string(a)) {
        meta.extra[name] = std::move(*s);
      }
      // Other non-string attributes are ignored: newer or foreign writers may add them.
      H5Eclear2(H5E_DEFAULT);
    }
    return meta;
  }

  void read_datasets(hid_t group) {
    auto t = open_dataset(group, "t", where_);
    if (!t)
      input_fail(where_, "dataset 't' is missing (required: t, q, dq and tau_J and/or tau_ext)");
    t_ = std::move(*t);
    if (t_.cls != H5T_FLOAT) {
      input_fail(where_,
                 "dataset 't' has " + class_name(t_.cls) + " type, expected floating point (s)");
    }
    if (t_.dims.size() != 1) {
      input_fail(where_, "dataset 't' has shape " + shape_str(t_.dims) +
                             ", expected (N): one timestamp per sample");
    }
    const hsize_t n = t_.dims[0];
    if (n == 0) input_fail(where_, "dataset 't' is empty; a log needs at least one sample");
    header_.samples = static_cast<Index>(n);

    Layout& layout = header_.layout;
    hsize_t dof = 0;
    for (Channel c : kAllChannels) {
      const std::string name(channel_name(c));
      auto d = open_dataset(group, name, where_);
      layout.set_channel(c, d.has_value());
      if (!d) {
        if (c == Channel::q || c == Channel::dq) {
          input_fail(where_, "dataset " + squote(name) + " is missing (q and dq are required)");
        }
        continue;
      }
      if (d->cls != H5T_FLOAT) {
        input_fail(where_, "dataset " + squote(name) + " has " + class_name(d->cls) +
                               " type, expected floating point (" + std::string(channel_unit(c)) +
                               ")");
      }
      if (c == Channel::q) {
        if (d->dims.size() != 2 || d->dims[0] != n) {
          input_fail(where_, "dataset 'q' has shape " + shape_str(d->dims) + ", expected (" +
                                 std::to_string(n) + ", dof) with " + std::to_string(n) +
                                 " rows like t");
        }
        dof = d->dims[1];
        if (dof < 1 || dof > static_cast<hsize_t>(kMaxJoints)) {
          input_fail(where_, "dataset 'q' has shape " + shape_str(d->dims) + ": joint count " +
                                 std::to_string(dof) + " is outside 1.." +
                                 std::to_string(kMaxJoints));
        }
        layout.dof = static_cast<int>(dof);
      } else if (d->dims != std::vector<hsize_t>{n, dof}) {
        input_fail(where_, "dataset " + squote(name) + " has shape " + shape_str(d->dims) +
                               ", expected " + shape_str({n, dof}) +
                               " (rows from t, joints from q)");
      }
      channels_[static_cast<size_t>(c)] = std::move(*d);
    }

    if (auto s = open_dataset(group, "state", where_)) {
      if (s->cls != H5T_INTEGER) {
        input_fail(where_, "dataset 'state' has " + class_name(s->cls) +
                               " type, expected integer behaviour-state codes");
      }
      if (s->dims != std::vector<hsize_t>{n}) {
        input_fail(where_, "dataset 'state' has shape " + shape_str(s->dims) + ", expected " +
                               shape_str({n}) + " like t");
      }
      layout.has_state = true;
      state_ = std::move(*s);
    }
    labels_ = open_dataset(group, "labels", where_);
  }

  LogHeader header_;
  Where where_;
  Handle file_;
  Dataset t_;
  std::array<std::optional<Dataset>, kChannelCount> channels_;
  std::optional<Dataset> state_;
  std::optional<Dataset> labels_;
  std::optional<SampleValidator> validator_;
  Index pos_ = 0;
  bool failed_ = false;
};

// ------------------------------------------------------------------ writing helpers

struct MemLabel {
  std::int32_t kind;
  double t_start;
  double t_end;
  std::int32_t joint;
};

}  // namespace

std::vector<std::string> detail::list_hdf5_logs(const fs::path& file) {
  QuietErrors quiet;
  Where where;
  where.file = file.string();
  const Handle f = open_file_readonly(file, where);
  auto names = root_group_names(f.get(), where);
  if (names.empty()) {
    input_fail(where,
               "contains no log groups (format v1 has one group per log at the root; see "
               "docs/formats.md)");
  }
  return names;
}

std::unique_ptr<LogReader> detail::open_hdf5_log(const LogRef& ref, const ReadOptions& options) {
  return std::make_unique<Hdf5LogReader>(ref, options);
}

// ------------------------------------------------------------------ writer

void Hdf5WriteOptions::validate() const {
  if (chunk_rows < 1 || chunk_rows > kMaxChunkRows) {
    throw ConfigError("Hdf5WriteOptions.chunk_rows = " + std::to_string(chunk_rows) +
                      ": must be in 1.." + std::to_string(kMaxChunkRows) + " samples");
  }
  if (deflate_level < 0 || deflate_level > 9) {
    throw ConfigError("Hdf5WriteOptions.deflate_level = " + std::to_string(deflate_level) +
                      ": must be in 0..9 (0 = no compression)");
  }
}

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
    const std::array<hsize_t, 2> chunk = {static_cast<hsize_t>(options.chunk_rows),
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
    // Shuffle only helps the deflate that follows it, so it is skipped without compression.
    if (options.deflate_level > 0) {
      if ((options.shuffle && H5Pset_shuffle(dcpl.get()) < 0) ||
          H5Pset_deflate(dcpl.get(), static_cast<unsigned>(options.deflate_level)) < 0) {
        io_fail("cannot set the compression filters of dataset " + squote(name));
      }
    }
    // The chunk being filled must stay cached across appends, or each partial append would
    // re-inflate and re-deflate it.
    const size_t chunk_bytes = static_cast<size_t>(options.chunk_rows) *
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

  /// Makes sure the disk holds `ahead` bytes past the temporary's end, and blocks for every hole
  /// below it, before HDF5 writes: HDF5 must never meet a full disk itself. A write or flush that
  /// fails inside HDF5 1.10 can leave a half-destroyed file whose close at exit
  /// (H5_term_library -> H5F__close_cb) crashes the process after the error was printed; freeing
  /// space afterwards does not help (measured: the close then fails instead). Reserved here, the
  /// ENOSPC is ours, reported before HDF5 has failed anything, and what HDF5 still has to write
  /// when the writer is closed fits in the space reserved before. Filesystems without fallocate
  /// (some network ones) are written without reservation.
  void reserve(std::uint64_t ahead) {
    if (space_fd < 0) return;
    struct stat st {};
    if (::fstat(space_fd, &st) != 0) return;
    const auto want = static_cast<off_t>(static_cast<std::uint64_t>(st.st_size) + ahead);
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
  if (options.deflate_level > 0 &&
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

void Hdf5Writer::begin_log(const Metadata& meta, const Layout& layout) {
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

void Hdf5Writer::append(const SampleBlock& block) {
  QuietErrors quiet;
  Impl& m = *impl_;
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
  // The disk space for the block first (Impl::reserve); one write per dataset, so the file's
  // bytes do not depend on the reservation.
  m.reserve(m.ahead_for_rows(n));
  m.append_rows(m.t_ds.get(), "t", H5T_NATIVE_DOUBLE, block.t.data(), n, 0);
  for (Channel c : kAllChannels) {
    if (!m.layout.has_channel(c)) continue;
    m.append_rows(m.channel_ds[static_cast<size_t>(c)].get(), std::string(channel_name(c)).c_str(),
                  H5T_NATIVE_DOUBLE, block[c].data(), n, dof);
  }
  if (m.layout.has_state)
    m.append_rows(m.state_ds.get(), "state", H5T_NATIVE_INT, block.state.data(), n, 0);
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
  if (!labels.empty()) {
    // Packed little-endian on disk (24 bytes per label) so outside readers need no padding rules.
    Handle ftype(H5Tcreate(H5T_COMPOUND, 24), H5Tclose);
    Handle mtype(H5Tcreate(H5T_COMPOUND, sizeof(MemLabel)), H5Tclose);
    if (!ftype.valid() || !mtype.valid() || H5Tinsert(ftype.get(), "kind", 0, H5T_STD_I32LE) < 0 ||
        H5Tinsert(ftype.get(), "t_start", 4, H5T_IEEE_F64LE) < 0 ||
        H5Tinsert(ftype.get(), "t_end", 12, H5T_IEEE_F64LE) < 0 ||
        H5Tinsert(ftype.get(), "joint", 20, H5T_STD_I32LE) < 0 ||
        H5Tinsert(mtype.get(), "kind", offsetof(MemLabel, kind), H5T_NATIVE_INT32) < 0 ||
        H5Tinsert(mtype.get(), "t_start", offsetof(MemLabel, t_start), H5T_NATIVE_DOUBLE) < 0 ||
        H5Tinsert(mtype.get(), "t_end", offsetof(MemLabel, t_end), H5T_NATIVE_DOUBLE) < 0 ||
        H5Tinsert(mtype.get(), "joint", offsetof(MemLabel, joint), H5T_NATIVE_INT32) < 0) {
      m.io_fail("cannot build the labels type");
    }
    std::vector<MemLabel> raw;
    raw.reserve(labels.size());
    for (const Label& l : labels)
      raw.push_back({static_cast<std::int32_t>(l.kind), l.t_start, l.t_end, l.joint});
    const hsize_t count = labels.size();
    Handle space(H5Screate_simple(1, &count, nullptr), H5Sclose);
    Handle lab_dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    if (!lab_dcpl.valid() || H5Pset_obj_track_times(lab_dcpl.get(), 0) < 0)
      m.io_fail("cannot prepare the labels dataset");
    Handle ds(H5Dcreate2(m.group.get(), "labels", ftype.get(), space.get(), H5P_DEFAULT,
                         lab_dcpl.get(), H5P_DEFAULT),
              H5Dclose);
    if (!space.valid() || !ds.valid() ||
        H5Dwrite(ds.get(), mtype.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, raw.data()) < 0) {
      m.io_fail("cannot write dataset 'labels'");
    }
  }
  m.written.insert(m.meta.name);
  m.close_log();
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
    writer.begin_log(log.meta, log.layout);
    writer.append(log.samples);
    writer.end_log(log.labels);
  }
  writer.commit();
}

}  // namespace dteach::log
