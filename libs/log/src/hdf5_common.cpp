// HDF5 back-end: the low-level helpers of hdf5_common.hpp (errors, attributes, datasets).
#include <algorithm>
#include <array>
#include <cstddef>
#include <fstream>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "hdf5_common.hpp"

namespace dteach::log::detail::hdf5 {

namespace fs = std::filesystem;

namespace {

// Above this a chunk is not worth caching: memory must stay bounded whatever the file says.
constexpr std::size_t kMaxChunkCache = std::size_t{256} << 20;
// HDF5 decodes a whole chunk to read any row of it, so a chunk's decoded size is memory the read
// needs whatever the block size: a file of a few MB can hold one deflate chunk of GBs. 128 MiB
// holds the largest chunk our writer makes (kMaxChunkRows rows of kMaxJoints doubles).
constexpr std::size_t kMaxChunkBytes = static_cast<std::size_t>(kMaxChunkRows) * kMaxJoints * 8;
static_assert(kMaxChunkBytes == std::size_t{128} << 20);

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

}  // namespace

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

}  // namespace dteach::log::detail::hdf5
