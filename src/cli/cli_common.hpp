#pragma once
// Shared pieces of the CLI subcommands: robot loading, output, progress.
#include <CLI/CLI.hpp>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "alcal/io/urdf_robot.hpp"
#include "alcal/kinematics/dh_chain.hpp"
#include "alcal/select/query_selector.hpp"

namespace alcal::cli {

// Each subcommand registers itself and returns the action run when it is chosen.
using Action = std::function<int()>;
struct Command {
  CLI::App* app;
  Action run;
};

// Adds --robot FILE (default: the embedded iCub right arm).
void add_robot_option(CLI::App* app, std::string& path,
                      const char* what = "robot description (TOML)");
DhChain load_robot_or_default(const std::string& path);

// --robot FILE (a TOML DH table, or a URDF file by its .urdf extension) with --base LINK
// and --tip LINK choosing the URDF chain (default: the root link and the only leaf).
struct RobotOption {
  std::string path, base, tip;
};
void add_robot_option(CLI::App* app, RobotOption& robot,
                      const char* what = "robot description (TOML or URDF)");
DhChain load_robot_or_default(const RobotOption& robot);

// A robot file as read: the chain, and for a URDF file the file itself (to write back).
struct LoadedRobot {
  DhChain chain;
  std::optional<UrdfRobot> urdf;
};
// `path` read with the --base/--tip of `links` when it is a URDF file; empty: the embedded arm.
LoadedRobot load_robot_file(const std::string& path, const RobotOption& links);
// `chain` as the robot file `out_path` names by its extension: a .urdf is `from`'s URDF
// with its joint origins rewritten, anything else a TOML DH table.
std::string robot_file_text(const LoadedRobot& from, const DhChain& chain, const std::string& out_path);

// The DIRECT backend named on the command line (--optimizer); sets `mode`.
// direct | direct-l (ours), nlopt-orig-direct | nlopt-orig-direct-l (NLopt's).
BoxMinimizer minimizer_by_name(const std::string& name, DirectMode& mode);

// Writes text to `path` atomically, or to stdout when path is empty.
void write_output(const std::string& path, const std::string& text);

// A progress line: a bar on a terminal (stderr), plain lines otherwise.
class Progress {
 public:
  explicit Progress(std::string label);
  void update(double fraction, const std::string& detail);
  void done();

 private:
  std::string label_;
  bool tty_;
  double start_;
  double last_print_ = -1;
};

void register_kinematics_commands(CLI::App& app, std::vector<Command>& out);
void register_nn_commands(CLI::App& app, std::vector<Command>& out);
void register_select_commands(CLI::App& app, std::vector<Command>& out);
void register_calib_commands(CLI::App& app, std::vector<Command>& out);
void register_export_commands(CLI::App& app, std::vector<Command>& out);

}  // namespace alcal::cli
