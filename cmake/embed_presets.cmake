# Writes OUTPUT, a C++ source holding every PRESET_DIR/*.yaml as a string (the column presets
# ship inside the library, so an installed or embedded dteach needs no data files to use them).
file(GLOB presets "${PRESET_DIR}/*.yaml")
list(SORT presets)
set(body "")
foreach(f IN LISTS presets)
  get_filename_component(name "${f}" NAME_WE)
  file(READ "${f}" text)
  string(APPEND body "    {\"${name}\", R\"dteach_preset(${text})dteach_preset\"},\n")
endforeach()
file(WRITE "${OUTPUT}.tmp" "// Generated from libs/log/presets/*.yaml by cmake/embed_presets.cmake; do not edit.
#include <span>
#include <string_view>

namespace dteach::log::detail {
struct PresetText {
  std::string_view name;
  std::string_view text;
};
std::span<const PresetText> preset_texts() noexcept {
  static constexpr PresetText kPresets[] = {
${body}  };
  return kPresets;
}
}  // namespace dteach::log::detail
")
file(COPY_FILE "${OUTPUT}.tmp" "${OUTPUT}" ONLY_IF_DIFFERENT)
file(REMOVE "${OUTPUT}.tmp")
