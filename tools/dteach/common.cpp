// Helpers shared by the subcommand files (declared in subcommands.hpp).
#include <cstdio>

#include "dteach/core/error.hpp"
#include "dteach/recognizer/params_io.hpp"
#include "subcommands.hpp"

namespace dteach::cli {

void write_stdout(std::string_view text) {
  if (std::fwrite(text.data(), 1, text.size(), stdout) != text.size() || std::fflush(stdout) != 0) {
    throw IoError("cannot write to standard output");
  }
}

recognizer::Params recognizer_params(const std::string& params_file,
                                     const std::vector<std::string>& sets,
                                     recognizer::Params base) {
  if (!params_file.empty()) base = recognizer::load_params(params_file);
  for (const auto& s : sets) recognizer::set_param(base, s);
  return base;
}

}  // namespace dteach::cli
