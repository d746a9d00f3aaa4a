// Placeholder: the subcommand lands with its issue.
#include "subcommands.hpp"

namespace dteach::cli {

void register_synth_dataset(CLI::App& /*synth*/) {}

}  // namespace dteach::cli
