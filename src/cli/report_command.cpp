#include "report_command.hpp"

#include <fmt/core.h>

#include <filesystem>

#include "alcal/core/atomic_file.hpp"
#include "alcal/core/error.hpp"
#include "alcal/io/measurement_csv.hpp"
#include "measurement_commands.hpp"

namespace alcal::cli {

namespace {

std::string json_path(const std::string& html) {
  const std::filesystem::path p(html);
  return (p.parent_path() / p.stem()).string() + ".json";
}

}  // namespace

void add_report_option(CLI::App* c, std::string& path) {
  c->add_option("--report", path,
                "also write a calibration report: this HTML file (self-contained, opens in any "
                "browser) and <stem>.json");
}

void write_report(const std::string& path, ReportInputs in) {
  in.command = command_line();
  in.date = report_date();
  in.machine = machine_description();
  const Report r = make_report(in);
  const std::string json = json_path(path);
  write_file_atomically(path, r.html);
  write_file_atomically(json, r.json);
  fmt::print("report: {} (and {})\n", path, json);
}

void register_report_command(CLI::App& app, std::vector<Command>& out) {
  auto* c = app.add_subcommand(
      "report",
      "A calibration report in one HTML file: errors before and after, over the workspace, the "
      "joint ranges covered, the identified parameters, error against measured poses");
  struct Opts {
    RobotOption robot;
    MeasurementOptions measured;
    std::string model, observability, out;
    std::vector<std::string> results;
  };
  auto o = std::make_shared<Opts>();
  add_robot_option(c, o->robot, "the nominal robot (the errors before calibration)");
  c->add_option("--measurements", o->measured.measurements,
                "held-out measurements (measurement CSV in the sensor's frame)")
      ->check(CLI::ExistingFile);
  c->add_option("--cell", o->measured.cell, "the identified cell (identify --cell-out)")
      ->check(CLI::ExistingFile);
  c->add_option("--length-unit", o->measured.length_unit, "length unit of the measurement CSV")
      ->capture_default_str();
  c->add_option("--model", o->model,
                "the calibrated model: a model file (.alm) or a robot file (identify --out)")
      ->check(CLI::ExistingFile);
  c->add_option("--results", o->results, "results CSV files (calibrate --out), any number")
      ->check(CLI::ExistingFile);
  c->add_option("--observability", o->observability,
                "the observability report of the identification (<stem>.observability.json)")
      ->check(CLI::ExistingFile);
  c->add_option("--out", o->out, "the report (HTML); its JSON goes to <stem>.json")->required();
  out.push_back({c, [=] {
                   const RobotSource robot = load_robot_file(o->robot.path, o->robot);
                   double scale = 1;
                   try {
                     scale = length_unit_scale(o->measured.length_unit);
                   } catch (const ConfigError& e) {
                     throw ConfigError(std::string("--length-unit: ") + e.what());
                   }
                   ReportInputs in =
                       report_inputs(robot, {o->measured.measurements, o->measured.cell, o->model,
                                             o->observability, o->results, scale});
                   write_report(o->out, in);
                   return 0;
                 }});
}

}  // namespace alcal::cli
