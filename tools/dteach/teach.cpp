// Placeholder: the subcommand lands with its issue.
#include "subcommands.hpp"

namespace dteach::cli {

void register_teach(CLI::App& /*app*/) {}

}  // namespace dteach::cli
