// alcal: active-learning self-calibration of robot arms. The CLI is the only place
// that prints; library errors arrive as exceptions and end in a message and exit 1.
#include <fmt/core.h>

#include <cstdio>
#include <exception>
#include <string>

#include "alcal/core/isa.hpp"
#include "alcal/version.hpp"
#include "cli_common.hpp"

namespace {

int run_cli(int argc, char** argv) {
  CLI::App app{
      "alcal: active-learning self-calibration of robot arms (MLP + GSx/iGS/McD + DIRECT)"};
  app.require_subcommand(1);
  app.fallthrough();  // --isa after the subcommand's name too
  app.set_version_flag("--version", [] {
    std::string runs;
    for (alcal::Isa isa : alcal::supported_isas())
      runs += (runs.empty() ? "" : ", ") + std::string(alcal::isa_name(isa));
    return fmt::format("alcal {} (kernels: {}; this machine runs {})", ALCAL_VERSION,
                       alcal::isa_name(alcal::active_isa()), runs);
  });
  std::string isa;
  app.add_option("--isa", isa,
                 "Instruction set of the kernels: generic, avx2 or avx512 (default: the best "
                 "this CPU runs, or the environment's ALCAL_ISA); the results of generic differ "
                 "in the last bits")
      ->check(CLI::IsMember({"generic", "avx2", "avx512"}));
  alcal::cli::set_command_line(argc, argv);
  std::vector<alcal::cli::Command> commands;
  alcal::cli::register_kinematics_commands(app, commands);
  alcal::cli::register_nn_commands(app, commands);
  alcal::cli::register_select_commands(app, commands);
  alcal::cli::register_calib_commands(app, commands);
  alcal::cli::register_export_commands(app, commands);
  alcal::cli::register_report_command(app, commands);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    if (!isa.empty()) alcal::set_isa(alcal::choose_isa(alcal::supported_isas(), isa, "--isa"));
    alcal::active_isa();  // a bad ALCAL_ISA fails here, before any work
    for (auto& c : commands)
      if (c.app->parsed()) return c.run();
  } catch (const std::exception& e) {
    std::fflush(stdout);
    fmt::print(stderr, "alcal: error: {}\n", e.what());
    return 1;
  }
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  // Anything that escapes (building the option tree, printing) still ends in a message.
  try {
    return run_cli(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "alcal: error: %s\n", e.what());
  } catch (...) {
    std::fprintf(stderr, "alcal: error: unknown failure\n");
  }
  return 1;
}
