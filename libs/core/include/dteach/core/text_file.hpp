#pragma once
/// Whole small text files (calibrations, URDFs, scenarios, params): read once, parsed from memory.
#include <cstddef>
#include <filesystem>
#include <string>

namespace dteach {

/// Largest text file read whole [bytes]: far above any calibration, URDF or scenario, small
/// enough that a wrong path (a log, a device, a pipe that never ends) cannot exhaust memory.
inline constexpr std::size_t kMaxTextFileBytes = std::size_t{64} << 20;

/// Contents of `file`; InputError "file '<file>': cannot open <what>" when it cannot be opened,
/// and one naming the problem for a directory, a read error or a file above kMaxTextFileBytes.
/// Pipes and process substitutions (`--params <(...)`) are read like files.
[[nodiscard]] std::string read_text_file(const std::filesystem::path& file, const std::string& what);

}  // namespace dteach
