// placeholder: being written
#include "subcommands.hpp"
namespace dteach::cli {
void register_convert(CLI::App& app) { (void)app; }
}
