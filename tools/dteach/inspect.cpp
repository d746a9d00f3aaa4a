// placeholder: being written
#include "subcommands.hpp"
namespace dteach::cli {
void register_inspect(CLI::App& app) { (void)app; }
}
