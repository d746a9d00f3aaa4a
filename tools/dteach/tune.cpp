// Placeholder: the subcommand lands with its issue.
#include "subcommands.hpp"

namespace dteach::cli {

void register_tune(CLI::App& /*app*/) {}

}  // namespace dteach::cli
