// Placeholder: the subcommand lands with its issue.
#include "subcommands.hpp"

namespace dteach::cli {

void register_identify(CLI::App& /*app*/) {}

}  // namespace dteach::cli
