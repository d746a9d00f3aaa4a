// HDF5 back-end: the writer's options, their `--compression` spelling and the availability of
// the plugin filters (docs/formats.md).
#include <string>

#include "hdf5_common.hpp"

namespace dteach::log {

using namespace detail::hdf5;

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

namespace detail::hdf5 {

const PluginFilter* plugin_filter(Hdf5Codec codec) noexcept {
  // Debian's hdf5-filter-plugin ships LZ4; no Debian package ships the Zstandard filter.
  static constexpr PluginFilter kLz4{32004, "lz4", "LZ4",
                                     "install Debian's hdf5-filter-plugin package"};
  static constexpr PluginFilter kZstd{
      32015, "zstd", "Zstandard",
      "install a build of the HDF Group's hdf5_plugins (H5Zzstd; Debian has no package of it)"};
  switch (codec) {
    case Hdf5Codec::lz4:
      return &kLz4;
    case Hdf5Codec::zstd:
      return &kZstd;
    case Hdf5Codec::deflate:
      break;
  }
  return nullptr;
}

std::string missing_plugin(const PluginFilter& f) {
  return "the HDF5 " + std::string(f.title) + " filter plugin (filter id " + std::to_string(f.id) +
         ") is not available to this HDF5 library; " + f.install +
         " or point HDF5_PLUGIN_PATH at its directory, or use deflate (readable without plugins)";
}

bool filter_available(H5Z_filter_t id) {
  QuietErrors quiet;
  const htri_t avail = H5Zfilter_avail(id);
  H5Eclear2(H5E_DEFAULT);
  return avail > 0;
}

}  // namespace detail::hdf5

Hdf5WriteOptions parse_hdf5_compression(const std::string& spec, const std::string& option) {
  Hdf5WriteOptions o;
  auto bad = [&](const std::string& rule) -> ConfigError {
    return ConfigError(option + " = " + spec + ": " + rule);
  };
  if (spec == "none") {
    o.deflate_level = 0;
    o.shuffle = false;
  } else if (spec == "deflate") {
    o.deflate_level = 1;
  } else if (spec.rfind("deflate:", 0) == 0) {
    const std::string level = spec.substr(8);
    if (level.size() != 1 || level[0] < '0' || level[0] > '9') {
      throw bad("deflate:LEVEL needs a level 0..9 (0 = uncompressed)");
    }
    o.deflate_level = level[0] - '0';
    o.shuffle = o.deflate_level > 0;
  } else if (spec == "lz4" || spec == "zstd") {
    o.codec = spec == "lz4" ? Hdf5Codec::lz4 : Hdf5Codec::zstd;
    const PluginFilter& f = *plugin_filter(o.codec);
    if (!filter_available(f.id)) throw bad(missing_plugin(f));
  } else {
    throw bad("expected none, deflate, deflate:LEVEL (0..9), lz4 or zstd");
  }
  return o;
}

std::string hdf5_compression_name(const Hdf5WriteOptions& options) {
  if (const PluginFilter* f = plugin_filter(options.codec)) return f->name;
  if (options.deflate_level == 0) return "none";
  return "deflate:" + std::to_string(options.deflate_level);
}

}  // namespace dteach::log
