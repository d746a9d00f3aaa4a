// HDF5 back-end: dataset 'labels' of a log group, read (checked against the file's real size
// before anything is allocated) and written (packed little-endian, docs/formats.md).
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "hdf5_common.hpp"

namespace dteach::log::detail::hdf5 {

namespace {

// Labels are held in memory with the header; beyond this many a file is not a log's annotation but an attack or a
// corruption (a 1 kHz log of 10 h has 36 M samples; a label spans many of them).
constexpr hsize_t kMaxLabels = hsize_t{1} << 22;
// zlib's deflate cannot compress by more than about 1032:1, so a labels dataset that would decode
// to more than this many times its stored bytes is not what its extent says it is.
constexpr hsize_t kMaxDecodeRatio = 1100;
// Labels are read in slices of this many, so their raw copy stays small.
constexpr hsize_t kLabelSlice = hsize_t{1} << 16;

/// The labels compound as read into memory: HDF5 converts members by name, so member order and
/// integer/float widths in the file do not matter. 64-bit integers keep out-of-range codes
/// visible instead of letting the conversion saturate them.
struct RawLabel {
  std::int64_t kind;
  double t_start;
  double t_end;
  std::int64_t joint;
};

struct MemLabel {
  std::int32_t kind;
  double t_start;
  double t_end;
  std::int32_t joint;
};

}  // namespace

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
  // The compound conversion goes through HDF5's type-conversion and background buffers, by
  // default 1 MiB each and zero-filled on every read: sized to one slice instead (on small logs
  // that fill was half the cost of reading the log).
  Handle dxpl(H5Pcreate(H5P_DATASET_XFER), H5Pclose);
  const size_t elem = std::max(sizeof(RawLabel), H5Tget_size(d.type.get()));
  const auto slice = static_cast<size_t>(std::max<hsize_t>(1, std::min(count, kLabelSlice)));
  if (!dxpl.valid() || H5Pset_buffer(dxpl.get(), elem * slice, nullptr, nullptr) < 0) {
    input_fail(where, "cannot prepare reading " + what + " (" + hdf5_detail() + ")");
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
          H5Dread(d.ds.get(), mem.get(), mspace.get(), d.space.get(), dxpl.get(), raw.data()) <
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

void write_labels(hid_t group, std::span<const Label> labels,
                  const std::function<void(const std::string&)>& io_fail) {
  if (labels.empty()) return;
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
    io_fail("cannot build the labels type");
  }
  std::vector<MemLabel> raw;
  raw.reserve(labels.size());
  for (const Label& l : labels)
    raw.push_back({static_cast<std::int32_t>(l.kind), l.t_start, l.t_end, l.joint});
  const hsize_t count = labels.size();
  Handle space(H5Screate_simple(1, &count, nullptr), H5Sclose);
  Handle lab_dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  if (!lab_dcpl.valid() || H5Pset_obj_track_times(lab_dcpl.get(), 0) < 0)
    io_fail("cannot prepare the labels dataset");
  Handle ds(H5Dcreate2(group, "labels", ftype.get(), space.get(), H5P_DEFAULT, lab_dcpl.get(),
                       H5P_DEFAULT),
            H5Dclose);
  if (!space.valid() || !ds.valid() ||
      H5Dwrite(ds.get(), mtype.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, raw.data()) < 0) {
    io_fail("cannot write dataset 'labels'");
  }
}

}  // namespace dteach::log::detail::hdf5
