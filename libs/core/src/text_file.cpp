#include "dteach/core/text_file.hpp"

#include <fstream>
#include <system_error>

#include "dteach/core/error.hpp"

namespace dteach {

std::string read_text_file(const std::filesystem::path& file, const std::string& what) {
  const std::string prefix = "file '" + file.string() + "': ";
  std::error_code ec;
  // A directory opens as a stream on Linux and reads as empty: refuse it by name instead.
  if (std::filesystem::is_directory(file, ec)) {
    throw InputError(prefix + "is a directory, expected a " + what);
  }
  std::ifstream f(file, std::ios::binary);
  if (!f) throw InputError(prefix + "cannot open " + what);
  std::string out;
  constexpr std::size_t kPiece = std::size_t{1} << 16;
  while (true) {
    const std::size_t have = out.size();
    out.resize(have + kPiece);
    f.read(out.data() + have, static_cast<std::streamsize>(kPiece));
    out.resize(have + static_cast<std::size_t>(f.gcount()));
    if (out.size() > kMaxTextFileBytes) {
      throw InputError(prefix + "larger than " + std::to_string(kMaxTextFileBytes >> 20) +
                       " MiB, too large for a " + what);
    }
    if (f.eof()) break;
    if (!f) throw InputError(prefix + "cannot read " + what);
  }
  return out;
}

}  // namespace dteach
