// HDF5 log reader on structured files. The input describes an HDF5 file: its groups, attributes of
// any class and shape, datasets of any class, rank, shape, storage (contiguous, compact, chunked,
// deflated) and values, written by libhdf5 with the oldest or the newest object-header format,
// then now and then cut at a chosen byte (a truncated copy, a power loss). Every log is then
// listed, streamed and inspected, and the file read as a trajectory: whatever the description,
// the answer is a read or a documented one-line error.
//
// Why not mutate the file's bytes: those mutations mostly exercise libhdf5's own parsers of its
// object headers, which crash on some corrupted ones (docs/reliability.md); what dteach decides
// (names, classes, shapes, extents, values, labels) is reached by describing files instead. A zero
// byte always chooses the valid option, so the empty input is a valid 7-dof log.
#include <hdf5.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "dteach/behavior/trajectory.hpp"
#include "dteach/log/log.hpp"
#include "fuzz_common.hpp"
#include "log_reader.hpp"

namespace {

using dteach::fuzz::Bytes;

/// An HDF5 identifier closed on scope exit (invalid ones are ignored).
class Id {
 public:
  Id(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  ~Id() {
    if (id_ >= 0) close_(id_);
  }
  [[nodiscard]] hid_t get() const noexcept { return id_; }
  [[nodiscard]] bool ok() const noexcept { return id_ >= 0; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

/// Eight input bytes as an integer of any value (no float-to-int conversion, which is UB out of range).
std::uint64_t bits(Bytes& b) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(b.byte()) << (8 * i);
  return v;
}

/// Up to 12 bytes of the input as a name or string value (any byte, NUL and '/' included).
std::string text(Bytes& b) {
  std::string s;
  const int n = b.byte() % 13;
  for (int i = 0; i < n; ++i) s.push_back(static_cast<char>(b.byte()));
  return s;
}

/// `fallback` when the mode byte is 0, else a name from the input.
std::string name_or(Bytes& b, const std::string& fallback) {
  return b.byte() % 4 == 0 ? fallback : text(b);
}

void write_string_attr(hid_t obj, const std::string& name, const std::string& value, bool vlen) {
  Id type(H5Tcopy(H5T_C_S1), H5Tclose);
  if (vlen) {
    H5Tset_size(type.get(), H5T_VARIABLE);
  } else {
    H5Tset_size(type.get(), value.empty() ? 1 : value.size());
  }
  Id space(H5Screate(H5S_SCALAR), H5Sclose);
  Id attr(H5Acreate2(obj, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
          H5Aclose);
  if (!attr.ok()) return;
  if (vlen) {
    const char* p = value.c_str();
    H5Awrite(attr.get(), type.get(), &p);
  } else {
    std::string padded = value.empty() ? std::string(1, '\0') : value;
    H5Awrite(attr.get(), type.get(), padded.data());
  }
}

template <class T>
void write_scalar_attr(hid_t obj, const std::string& name, hid_t file_type, hid_t mem_type, T v,
                       hsize_t count = 0) {
  Id space(count == 0 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &count, nullptr), H5Sclose);
  Id attr(H5Acreate2(obj, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT),
          H5Aclose);
  if (!attr.ok()) return;
  std::vector<T> values(count == 0 ? 1 : count, v);
  H5Awrite(attr.get(), mem_type, values.data());
}

/// The attribute `name` as the reader expects it (mode 0) or as something else.
void attribute(Bytes& b, hid_t obj, const std::string& name, const std::string& valid_string,
               double valid_number, bool is_string, bool is_integer) {
  const int mode = b.byte() % 11;
  switch (mode) {
    case 0:
      if (is_string) {
        write_string_attr(obj, name, valid_string, false);
      } else if (is_integer) {
        write_scalar_attr(obj, name, H5T_STD_I32LE, H5T_NATIVE_DOUBLE, valid_number);
      } else {
        write_scalar_attr(obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, valid_number);
      }
      return;
    case 1: return;  // absent
    case 2: write_string_attr(obj, name, text(b), false); return;
    case 3: write_string_attr(obj, name, b.byte() % 2 ? valid_string : text(b), true); return;
    case 4:
      write_scalar_attr(obj, name, H5T_STD_I32LE, H5T_NATIVE_INT32,
                        static_cast<std::int32_t>(static_cast<std::int8_t>(b.byte())) *
                            (b.byte() % 2 ? 1 : 1 << 20));
      return;
    case 5: {
      write_scalar_attr(obj, name, H5T_STD_I64BE, H5T_NATIVE_INT64,
                        static_cast<std::int64_t>(bits(b)));
      return;
    }
    case 6: write_scalar_attr(obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, b.value(2e3)); return;
    case 7:
      write_scalar_attr(obj, name, H5T_IEEE_F32BE, H5T_NATIVE_DOUBLE, b.value(2e3));
      return;
    case 8:  // an array where a scalar is expected
      write_scalar_attr(obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, valid_number,
                        1 + b.byte() % 3);
      return;
    case 9: {  // an unsigned integer, possibly beyond int64
      write_scalar_attr(obj, name, H5T_STD_U64LE, H5T_NATIVE_UINT64, bits(b));
      return;
    }
    default: {  // a null dataspace: an attribute with no value at all
      Id space(H5Screate(H5S_NULL), H5Sclose);
      Id attr(H5Acreate2(obj, name.c_str(), H5T_IEEE_F64LE, space.get(), H5P_DEFAULT,
                         H5P_DEFAULT),
              H5Aclose);
      return;
    }
  }
}

/// Dataset creation properties: contiguous, compact, chunked, deflated, shuffled, unlimited.
struct Storage {
  Id dcpl{H5Pcreate(H5P_DATASET_CREATE), H5Pclose};
  bool unlimited = false;
};

void choose_storage(Bytes& b, Storage& s, const std::vector<hsize_t>& dims) {
  // Contiguous by default: deflating many tiny chunks costs zlib a large state per chunk, and
  // executions per second are what fuzzing lives on.
  const int mode = b.byte() % 6;
  hsize_t bytes = 8;
  for (hsize_t d : dims) bytes *= d;
  if (mode == 0) return;
  if (mode == 1 && bytes < 60000) {
    H5Pset_layout(s.dcpl.get(), H5D_COMPACT);
    return;
  }
  if (dims.empty()) return;  // a scalar cannot be chunked
  s.unlimited = mode == 2 || mode == 5;
  // Chunks no larger than fixed dimensions (libhdf5 refuses those); rows may grow when unlimited.
  std::vector<hsize_t> chunk(dims.size());
  for (std::size_t i = 0; i < dims.size(); ++i) {
    const hsize_t c = (1 + b.byte() % 64) * (i == 0 ? 1 + b.byte() % 16 : 1);
    chunk[i] = i == 0 && s.unlimited ? c : std::max<hsize_t>(1, std::min(dims[i], c));
  }
  H5Pset_chunk(s.dcpl.get(), static_cast<int>(chunk.size()), chunk.data());
  if (mode == 2 || mode == 3) H5Pset_deflate(s.dcpl.get(), 1 + b.byte() % 9);
  if (mode == 4) {
    H5Pset_shuffle(s.dcpl.get());
    H5Pset_deflate(s.dcpl.get(), 4);
  }
}

/// Writes a dataset of `dims` from doubles, stored as `file_type` (numeric classes convert).
void dataset(Bytes& b, hid_t group, const std::string& name, hid_t file_type,
             const std::vector<hsize_t>& dims, const std::vector<double>& values) {
  Storage s;
  choose_storage(b, s, dims);
  std::vector<hsize_t> max = dims;
  if (s.unlimited && !max.empty()) max[0] = H5S_UNLIMITED;
  Id space(dims.empty() ? H5Screate(H5S_SCALAR)
                        : H5Screate_simple(static_cast<int>(dims.size()), dims.data(), max.data()),
           H5Sclose);
  Id ds(H5Dcreate2(group, name.c_str(), file_type, space.get(), H5P_DEFAULT, s.dcpl.get(),
                   H5P_DEFAULT),
        H5Dclose);
  if (!ds.ok() || values.empty()) return;
  H5Dwrite(ds.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
}

/// A per-sample dataset: valid shape, class and values by default, anything else on request.
void sample_dataset(Bytes& b, hid_t group, const std::string& name, hsize_t rows, hsize_t cols,
                    bool rank1, bool present_by_default, double scale,
                    const std::vector<double>& t) {
  const int mode = b.byte() % 12;
  const bool present = present_by_default ? mode != 1 : mode == 1 || mode > 2;
  if (!present) return;
  std::vector<hsize_t> dims = rank1 ? std::vector<hsize_t>{rows} : std::vector<hsize_t>{rows, cols};
  hid_t type = H5T_IEEE_F64LE;
  switch (mode) {
    case 3: type = H5T_STD_I32LE; break;
    case 4: type = H5T_IEEE_F32BE; break;
    case 5: dims.push_back(1 + b.byte() % 3); break;            // one rank too many
    case 6: dims.pop_back(); break;                             // one rank too few
    case 7: dims[0] += static_cast<hsize_t>(1 + b.byte() % 3); break;  // rows unlike t
    case 8: if (dims.size() > 1) dims[1] = b.byte() % 20; break; // joints unlike q
    case 9: type = H5T_STD_U8LE; break;
    default: break;
  }
  hsize_t count = 1;
  for (hsize_t d : dims) count *= d;
  std::vector<double> values(count);
  const bool fuzzed = mode >= 10;
  for (hsize_t i = 0; i < count; ++i) {
    if (fuzzed) {
      values[i] = b.value(scale);
    } else if (rank1) {
      values[i] = i < t.size() ? t[i] : static_cast<double>(i) * 1e-3;
    } else {
      values[i] = scale * 0.01 * static_cast<double>((i * 7919) % 200) / 200.0;
    }
  }
  dataset(b, group, name, type, dims, values);
}

struct RawLabel {
  std::int32_t kind;
  double t_start;
  double t_end;
  std::int32_t joint;
};

/// A labels dataset: valid compound (mode 0 or 1), members missing, extra or of other classes.
void labels(Bytes& b, hid_t group, double duration) {
  const int mode = b.byte() % 9;
  if (mode == 0) return;
  const hsize_t n = b.byte() % 6;
  std::vector<RawLabel> raw(n);
  for (auto& l : raw) {
    l.kind = b.byte() % 4 == 0 ? static_cast<std::int8_t>(b.byte()) : b.byte() % 4;
    l.t_start = b.byte() % 4 == 0 ? b.real() : duration * b.byte() / 255.0;
    l.t_end = b.byte() % 4 == 0 ? b.real() : l.t_start + duration * b.byte() / 2550.0;
    l.joint = static_cast<std::int8_t>(b.byte()) % 18;
  }
  Id mem(H5Tcreate(H5T_COMPOUND, sizeof(RawLabel)), H5Tclose);
  H5Tinsert(mem.get(), "kind", offsetof(RawLabel, kind), H5T_NATIVE_INT32);
  H5Tinsert(mem.get(), "t_start", offsetof(RawLabel, t_start), H5T_NATIVE_DOUBLE);
  H5Tinsert(mem.get(), "t_end", offsetof(RawLabel, t_end), H5T_NATIVE_DOUBLE);
  H5Tinsert(mem.get(), "joint", offsetof(RawLabel, joint), H5T_NATIVE_INT32);
  Id file(H5Tcreate(H5T_COMPOUND, 40), H5Tclose);
  const bool float_kind = mode == 3;
  H5Tinsert(file.get(), "kind", 0, float_kind ? H5T_IEEE_F64LE : H5T_STD_I64LE);
  H5Tinsert(file.get(), "t_start", 8, mode == 4 ? H5T_STD_I32LE : H5T_IEEE_F64LE);
  H5Tinsert(file.get(), "t_end", 16, H5T_IEEE_F64LE);
  if (mode != 5) H5Tinsert(file.get(), "joint", 24, H5T_STD_I16LE);  // mode 5: missing
  if (mode == 6) H5Tinsert(file.get(), "extra", 32, H5T_STD_I32LE);
  std::vector<hsize_t> dims{n};
  if (mode == 7) dims.push_back(2);
  Storage s;
  choose_storage(b, s, dims);
  std::vector<hsize_t> max = dims;
  if (s.unlimited) max[0] = H5S_UNLIMITED;
  Id space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), max.data()), H5Sclose);
  if (mode == 8) {  // not a compound at all
    dataset(b, group, "labels", H5T_STD_I32LE, dims, std::vector<double>(n, 1.0));
    return;
  }
  Id ds(H5Dcreate2(group, "labels", file.get(), space.get(), H5P_DEFAULT, s.dcpl.get(),
                   H5P_DEFAULT),
        H5Dclose);
  if (!ds.ok() || n == 0 || mode == 7) return;
  H5Dwrite(ds.get(), mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, raw.data());
}

void log_group(Bytes& b, hid_t file, int index) {
  const std::string name = name_or(b, "log" + std::to_string(index));
  Id group(H5Gcreate2(file, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
  if (!group.ok()) return;
  const int r = b.byte();
  const hsize_t rows = r == 0 ? 20 : static_cast<hsize_t>(r % 64) * (1 + b.byte() % 32);
  const int d = b.byte();
  const hsize_t dof = d == 0 ? 7 : static_cast<hsize_t>(d % 20);
  const int rate_mode = b.byte() % 4;
  const double rate = rate_mode == 0 ? 1000.0 : rate_mode == 1 ? b.value(5e3) : 1.0 + b.byte();

  attribute(b, group.get(), "robot", "panda", 0.0, true, false);
  attribute(b, group.get(), "dof", "7", static_cast<double>(dof), false, true);
  attribute(b, group.get(), "nominal_rate_hz", "1000", rate, false, false);
  attribute(b, group.get(), "source", "fuzz", 0.0, true, false);
  attribute(b, group.get(), "schema_version", "1", 1.0, false, true);
  for (int extra = b.byte() % 4; extra > 0; --extra) {
    const std::string key = text(b);
    attribute(b, group.get(), key, b.byte() % 2 ? "motor" : text(b), 1.0, true, false);
  }
  if (b.byte() % 8 == 1) attribute(b, group.get(), dteach::log::kLogKindKey, "motor", 0, true, false);

  // Timestamps: 1/rate apart by default, or stalled, stepping back, non-finite.
  std::vector<double> t(rows);
  const int t_mode = b.byte() % 4;
  for (hsize_t i = 0; i < rows; ++i) {
    t[i] = static_cast<double>(i) / (rate_mode == 0 ? 1000.0 : 100.0);
    if (t_mode == 1 && b.byte() % 8 == 0) t[i] = i > 0 ? t[i - 1] : 0.0;
    if (t_mode == 2) t[i] = b.value(1.0);
  }
  sample_dataset(b, group.get(), "t", rows, 1, true, true, 1.0, t);
  for (dteach::log::Channel c : dteach::log::kAllChannels) {
    const bool required = c == dteach::log::Channel::q || c == dteach::log::Channel::dq ||
                          c == dteach::log::Channel::tau_J;
    sample_dataset(b, group.get(), std::string(dteach::log::channel_name(c)), rows, dof, false,
                   required, c == dteach::log::Channel::q ? 3.0 : 50.0, t);
  }
  // Behaviour-state codes: integers by default, out-of-range codes, floats, other shapes.
  const int state_mode = b.byte() % 6;
  if (state_mode > 0) {
    std::vector<double> codes(rows);
    for (auto& c : codes) c = state_mode == 4 ? b.value(1e4) : b.byte() % 8;
    const hid_t type = state_mode == 2 ? H5T_IEEE_F64LE : state_mode == 5 ? H5T_STD_I64LE
                                                                          : H5T_STD_I32LE;
    std::vector<hsize_t> dims{rows};
    if (state_mode == 3) dims.push_back(1);
    dataset(b, group.get(), "state", type, dims, codes);
  }
  labels(b, group.get(), rows > 0 ? t.back() : 0.0);
  if (b.byte() % 16 == 1) {  // a subgroup or an unrelated dataset among the channels
    Id sub(H5Gcreate2(group.get(), text(b).c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
           H5Gclose);
  }
}

/// Writes the described file; returns false when libhdf5 refused to create it.
bool write_file(Bytes& b, const std::filesystem::path& path) {
  Id fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  if (b.byte() % 2 == 1) H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_LATEST, H5F_LIBVER_LATEST);
  Id file(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()), H5Fclose);
  if (!file.ok()) return false;
  attribute(b, file.get(), "dteach_format", "dteach-log", 0.0, true, false);
  attribute(b, file.get(), "schema_version", "1", 1.0, false, true);
  const int logs = 1 + b.byte() % 3;
  for (int i = 0; i < logs; ++i) log_group(b, file.get(), i);
  if (b.byte() % 16 == 1) {  // a dataset at the root, where logs are groups
    dataset(b, file.get(), text(b), H5T_IEEE_F64LE, {3}, {1.0, 2.0, 3.0});
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const dteach::fuzz::ScratchFile file("log.h5");
  static const bool quiet = [] { return H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr) >= 0; }();
  static_cast<void>(quiet);
  // The first byte says whether NaN is allowed, the last where to cut (below 192: no cut).
  Bytes b(data, size);
  const bool allow_nan = b.byte() % 2 == 1;
  const int cut = size > 1 ? data[size - 1] : 0;
  const std::filesystem::path& path = file.write(nullptr, 0);
  if (!write_file(b, path)) return 0;
  if (cut >= 192) {
    std::error_code ec;
    const auto bytes = std::filesystem::file_size(path, ec);
    if (!ec) std::filesystem::resize_file(path, bytes * static_cast<unsigned>(cut - 192) / 64, ec);
  }
  dteach::fuzz::expect_documented_errors_only(
      [&] { dteach::fuzz::read_every_log(path, allow_nan); });
  dteach::fuzz::expect_documented_errors_only(
      [&] { static_cast<void>(dteach::behavior::read_trajectory(path)); });
  return 0;
}
