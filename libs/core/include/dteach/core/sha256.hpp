#pragma once
/// SHA-256 (FIPS 180-4) of files, for the provenance of tuned calibrations.
#include <filesystem>
#include <string>
#include <string_view>

namespace dteach {

/// Lower-case hex SHA-256 of `bytes`.
[[nodiscard]] std::string sha256_hex(std::string_view bytes);
/// Lower-case hex SHA-256 of a file's content (IoError naming the file).
[[nodiscard]] std::string sha256_file(const std::filesystem::path& file);

}  // namespace dteach
