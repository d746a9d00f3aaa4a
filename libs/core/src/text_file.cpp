#include "dteach/core/text_file.hpp"

#include <fstream>
#include <sstream>

#include "dteach/core/error.hpp"

namespace dteach {

std::string read_text_file(const std::filesystem::path& file, const std::string& what) {
  std::ifstream f(file, std::ios::binary);
  if (!f) throw InputError("file '" + file.string() + "': cannot open " + what);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

}  // namespace dteach
