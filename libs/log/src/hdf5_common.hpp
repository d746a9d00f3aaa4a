#pragma once
/// Private to the HDF5 format v1 back-end (docs/formats.md): what its reader, writer and labels
/// code share. Handles that close themselves, the guard that keeps HDF5 from printing, one-line
/// messages with HDF5's innermost error, and the checked reading of attributes and datasets.
///
/// Every entry point silences HDF5's automatic error-stack printing for its duration
/// (QuietErrors) and turns a failed HDF5 call into one dteach exception line; the innermost HDF5
/// error description is kept in parentheses because it is usually the only precise hint
/// ("truncated file: eof = ...").
#include <hdf5.h>

#include <array>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "dteach/log/io.hpp"

namespace dteach::log::detail::hdf5 {

inline constexpr const char* kFormatAttr = "dteach_format";
inline constexpr Index kMaxChunkRows = Index{1} << 20;
inline constexpr const char* kFormatName = "dteach-log";
// HDF5's default per-dataset chunk cache. A chunk that does not fit is decoded again on every
// partial access, i.e. once per block instead of once per chunk, so larger caches are requested.
inline constexpr std::size_t kDefaultChunkCache = std::size_t{1} << 20;

/// A compression filter that HDF5 loads as a plugin (Hdf5Codec::lz4, zstd).
struct PluginFilter {
  H5Z_filter_t id;       ///< the registered filter id
  const char* name;      ///< the `--compression` value
  const char* title;     ///< for messages
  const char* install;   ///< what makes it available
};
/// The plugin filter of `codec`; nullptr for the built-in deflate.
[[nodiscard]] const PluginFilter* plugin_filter(Hdf5Codec codec) noexcept;
/// "the HDF5 LZ4 filter plugin (filter id 32004) is not available ...; install ...".
[[nodiscard]] std::string missing_plugin(const PluginFilter& f);
/// H5Zfilter_avail, which loads a plugin filter on first use; false on an HDF5 error.
[[nodiscard]] bool filter_available(H5Z_filter_t id);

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
[[nodiscard]] std::string hdf5_detail();

[[noreturn]] void input_fail(const Where& where, const std::string& what);

/// Names from the file (groups, datasets, attributes) quoted for a one-line message.
[[nodiscard]] std::string squote(const std::string& s);
/// "(3, 7)": a dataset shape for messages.
[[nodiscard]] std::string shape_str(const std::vector<hsize_t>& dims);
/// "an integer", "a compound", ...: a type class for messages.
[[nodiscard]] std::string class_name(H5T_class_t cls);

// ------------------------------------------------------------------ reading helpers

[[nodiscard]] Handle open_file_readonly(const std::filesystem::path& file, const Where& where);

/// Names of the top-level groups reached by hard links (soft and external links would list a
/// log twice or reach into other files), in name order.
[[nodiscard]] std::vector<std::string> root_group_names(hid_t file, const Where& where);

[[nodiscard]] std::vector<std::string> attribute_names(hid_t obj, const Where& where);

/// An open attribute with its type class and element count.
struct Attr {
  Handle attr;
  Handle type;
  H5T_class_t cls = H5T_NO_CLASS;
  hssize_t points = 0;
  std::string name;
  std::string owner;  ///< "group" or "root group", for messages
};

[[nodiscard]] Attr open_attr(hid_t obj, const std::string& name, const std::string& owner,
                             const Where& where);
[[nodiscard]] std::string attr_label(const Attr& a);
/// The attribute's value when it is a scalar string, else nullopt.
[[nodiscard]] std::optional<std::string> try_read_string(const Attr& a);
[[nodiscard]] std::string read_string_attr(const Attr& a, const Where& where);
[[nodiscard]] long long read_integer_attr(const Attr& a, const Where& where);
[[nodiscard]] double read_number_attr(const Attr& a, const Where& where);
void check_schema_version(long long v, const std::string& owner, const Where& where);
/// Root attributes are optional (files written by h5py skip them) but must not contradict.
void check_root_attributes(hid_t file, const Where& where);

/// An open dataset with its file dataspace (reused for hyperslab selections) and shape.
struct Dataset {
  std::string name;
  Handle ds;
  Handle space;
  Handle type;
  H5T_class_t cls = H5T_NO_CLASS;
  std::vector<hsize_t> dims;
};

/// The dataset `name` of `group`, nullopt when there is no such link; InputError when it is not
/// a dataset or its chunks decode beyond what this reader allows.
[[nodiscard]] std::optional<Dataset> open_dataset(hid_t group, const std::string& name,
                                                  const Where& where);
/// Reads rows [first, first + rows) of a 1-D (cols == 0) or 2-D dataset into `buf`.
void read_rows(Dataset& d, hid_t mem_type, void* buf, Index first, Index rows, int cols,
               const Where& where);

// ------------------------------------------------------------------ labels (hdf5_labels.cpp)

/// Reads and checks dataset 'labels' of a log of `dof` joints (InputError naming the label).
[[nodiscard]] std::vector<Label> read_labels(Dataset& d, int dof, const Where& where);
/// Writes dataset 'labels' into `group`; nothing for no labels. `io_fail` is given what failed
/// and must throw (the writer's IoError naming its file, log and HDF5's detail).
void write_labels(hid_t group, std::span<const Label> labels,
                  const std::function<void(const std::string&)>& io_fail);

}  // namespace dteach::log::detail::hdf5
