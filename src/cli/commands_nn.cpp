#include "cli_common.hpp"
namespace alcal::cli {
void register_nn_commands(CLI::App&, std::vector<Command>&) {}
}  // namespace alcal::cli
