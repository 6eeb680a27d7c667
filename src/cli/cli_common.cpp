#include "cli_common.hpp"

#include <fmt/core.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "alcal/core/atomic_file.hpp"
#include "alcal/core/error.hpp"
#include "alcal/experiment/optimizer.hpp"
#include "alcal/io/robot_file.hpp"

namespace alcal::cli {
namespace {
double now_seconds() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}
}  // namespace

namespace {
std::string& command_line_text() {
  static std::string text;
  return text;
}
}  // namespace

void set_command_line(int argc, char** argv) {
  std::string& t = command_line_text();
  t.clear();
  for (int i = 0; i < argc; ++i) t += (i ? " " : "") + std::string(argv[i]);
}

const std::string& command_line() { return command_line_text(); }

void add_robot_option(CLI::App* app, std::string& path, const char* what) {
  app->add_option("--robot", path, std::string(what) + "; default: the embedded iCub right arm")
      ->check(CLI::ExistingFile);
}

DhChain load_robot_or_default(const std::string& path) { return load_robot_file(path, {}).chain; }

void add_robot_option(CLI::App* app, RobotOption& robot, const char* what) {
  add_robot_option(app, robot.path, what);
  app->add_option("--base", robot.base,
                  "URDF robots: the chain's base link (default: the root link)");
  app->add_option("--tip", robot.tip,
                  "URDF robots: the chain's tip link (default: the only leaf below the base)");
  app->add_option("--gravity", robot.gravity,
                  "gravity in the robot's base frame, x,y,z [m/s^2], what joint compliance "
                  "carries (default: the robot file's gravity, else 0,0,-9.81)")
      ->expected(3)
      ->delimiter(',');
}

DhChain load_robot_or_default(const RobotOption& robot) {
  return load_robot_file(robot.path, robot).chain;
}

std::optional<Eigen::Vector3d> gravity_option(const RobotOption& robot) {
  if (robot.gravity.empty()) return std::nullopt;
  const Eigen::Vector3d g(robot.gravity.data());
  if (!g.allFinite()) throw ConfigError("--gravity: three finite numbers x,y,z [m/s^2]");
  return g;
}

RobotSource load_robot_file(const std::string& path, const RobotOption& links) {
  // The library names the fields; here the flags (which a user of the CLI typed).
  if (!is_urdf_file(path) && (!links.base.empty() || !links.tip.empty()))
    throw ConfigError(
        "--base and --tip choose the chain of a URDF robot (a .urdf file); " +
        (path.empty() ? std::string("no --robot given") : "--robot " + path + " is not one"));
  RobotSource robot = load_robot_source(path, {.base_link = links.base, .tip_link = links.tip});
  if (const auto g = gravity_option(links)) robot.chain = robot.chain.with_gravity(*g);
  return robot;
}

Model load_model_option(const std::string& path, const RobotOption& robot,
                        bool gravity_for_model_only) {
  Model model = load_model(path);
  const auto g = gravity_option(robot);
  if (!g) return model;
  if (model.base)
    model.base = model.base->with_gravity(*g);
  else if (gravity_for_model_only)
    throw ConfigError("--gravity: " + path +
                      " is a network without kinematics (not a hybrid): gravity does not enter it");
  return model;
}

Dataset read_clampable_dataset(const std::string& path, const DhChain& chain,
                               const ReadOptions& opt) {
  try {
    return read_dataset(path, chain, opt);
  } catch (const AngleOutsideLimits& e) {
    throw AngleOutsideLimits(std::string(e.what()) + " (use --clamp to accept)");
  }
}

BoxMinimizer minimizer_for_option(const std::string& name, DirectMode& mode) {
  try {
    return alcal::minimizer_by_name(name, mode);
  } catch (const ConfigError& e) {
    throw ConfigError(std::string("--") + e.what());  // "optimizer: ..." names the option
  }
}

std::string beside(const std::string& path, const std::string& suffix) {
  const std::filesystem::path p(path);
  return (p.parent_path() / (p.stem().string() + suffix)).string();
}

void write_output(const std::string& path, const std::string& text) {
  if (path.empty())
    std::fwrite(text.data(), 1, text.size(), stdout);
  else
    write_file_atomically(path, text);
}

void print_unidentifiable(
    const std::vector<std::vector<std::pair<std::string, double>>>& directions) {
  for (std::size_t d = 0; d < directions.size(); ++d) {
    std::string terms;
    for (const auto& [name, w] : directions[d])
      terms += fmt::format("{}{:+.2f} {}", terms.empty() ? "" : " ", w, name);
    fmt::print("  unidentifiable direction {}: {}\n", d + 1, terms.empty() ? "(spread)" : terms);
  }
}

Progress::Progress(std::string label)
    : label_(std::move(label)), tty_(::isatty(2) != 0), start_(now_seconds()) {}

void Progress::update(double fraction, const std::string& detail) {
  const double t = now_seconds() - start_;
  // Plain lines at most every 5 s (logs stay short); a bar at most 10 times a second.
  if (t - last_print_ < (tty_ ? 0.1 : 5.0) && fraction < 1.0) return;
  last_print_ = t;
  const double eta = fraction > 0 ? t * (1 - fraction) / fraction : 0;
  if (tty_) {
    const int width = 30, filled = static_cast<int>(fraction * width);
    fmt::print(stderr, "\r{} [{}{}] {:5.1f}% {} ETA {:.0f}s   ", label_, std::string(filled, '#'),
               std::string(width - filled, '.'), 100 * fraction, detail, eta);
  } else {
    fmt::print(stderr, "{}: {:5.1f}% {} (elapsed {:.0f}s, ETA {:.0f}s)\n", label_, 100 * fraction,
               detail, t, eta);
  }
  std::fflush(stderr);
}

void Progress::done() {
  if (tty_) fmt::print(stderr, "\n");
}

}  // namespace alcal::cli
