#include "experiment_command.hpp"
namespace alcal::cli {
void register_experiment_commands(CLI::App&, std::vector<Command>&) {}
}  // namespace alcal::cli
