#include "cli_common.hpp"
namespace alcal::cli {
void register_calib_commands(CLI::App&, std::vector<Command>&) {}
}  // namespace alcal::cli
