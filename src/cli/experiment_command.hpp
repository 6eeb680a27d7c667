#pragma once
#include "cli_common.hpp"
namespace alcal::cli {
void register_experiment_commands(CLI::App& app, std::vector<Command>& out);
}
