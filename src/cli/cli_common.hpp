#pragma once
// Shared pieces of the CLI subcommands: robot loading, output, progress.
#include <CLI/CLI.hpp>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "alcal/io/csv.hpp"
#include "alcal/io/robot_source.hpp"
#include "alcal/kinematics/dh_chain.hpp"
#include "alcal/model/model.hpp"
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
  std::vector<double> gravity;  // --gravity x,y,z: replaces the robot file's; empty: keep it
};
void add_robot_option(CLI::App* app, RobotOption& robot,
                      const char* what = "robot description (TOML or URDF)");
DhChain load_robot_or_default(const RobotOption& robot);
// --gravity, checked finite; none when not given.
std::optional<Eigen::Vector3d> gravity_option(const RobotOption& robot);
// A model file, its hybrid base under --gravity when given (what its joint compliance
// carries). A plain network has no kinematics for gravity to act on: with --gravity that
// is an error when the model is all the command uses (`gravity_for_model_only`).
Model load_model_option(const std::string& path, const RobotOption& robot,
                        bool gravity_for_model_only);

// `path` (load_robot_source) with the chain --base/--tip of `links` choose; empty: the embedded
// arm.
RobotSource load_robot_file(const std::string& path, const RobotOption& links);

// read_dataset for a command that has --clamp: an angle outside the limits says how to accept it.
Dataset read_clampable_dataset(const std::string& path, const DhChain& chain,
                               const ReadOptions& opt);

// The DIRECT backend named on the command line (--optimizer); sets `mode`.
// direct | direct-l (ours), nlopt-orig-direct | nlopt-orig-direct-l (NLopt's).
BoxMinimizer minimizer_for_option(const std::string& name, DirectMode& mode);

// The file next to `path` named <path's stem><suffix> (results.csv, ".timing.csv":
// results.timing.csv).
std::string beside(const std::string& path, const std::string& suffix);

// Writes text to `path` atomically, or to stdout when path is empty.
void write_output(const std::string& path, const std::string& text);

// Prints each unidentifiable direction of an identification as
// "  unidentifiable direction k: +0.71 link1.theta -0.71 j1 sin q".
void print_unidentifiable(
    const std::vector<std::vector<std::pair<std::string, double>>>& directions);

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

// The command line as typed (argv joined by spaces), for reports; main sets it.
void set_command_line(int argc, char** argv);
const std::string& command_line();

void register_kinematics_commands(CLI::App& app, std::vector<Command>& out);
void register_nn_commands(CLI::App& app, std::vector<Command>& out);
void register_select_commands(CLI::App& app, std::vector<Command>& out);
void register_calib_commands(CLI::App& app, std::vector<Command>& out);
void register_export_commands(CLI::App& app, std::vector<Command>& out);
void register_report_command(CLI::App& app, std::vector<Command>& out);

}  // namespace alcal::cli
