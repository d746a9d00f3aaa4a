#pragma once
/// Whole small text files (calibrations, URDFs): read once, parsed from memory.
#include <filesystem>
#include <string>

namespace dteach {

/// Contents of `file`; InputError "file '<file>': cannot open <what>" when it cannot be opened.
[[nodiscard]] std::string read_text_file(const std::filesystem::path& file, const std::string& what);

}  // namespace dteach
