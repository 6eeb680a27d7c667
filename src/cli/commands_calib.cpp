// alcal calibrate | experiment | merge
#include <fmt/core.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>

#include "alcal/core/atomic_file.hpp"
#include "alcal/core/error.hpp"
#include "alcal/io/results_file.hpp"
#include "alcal/io/robot_file.hpp"
#include "alcal/io/scenario_file.hpp"
#include "cli_common.hpp"
#include "experiment_command.hpp"
#include "replay_command.hpp"
#include "report_command.hpp"
#include "setting_options.hpp"

namespace alcal::cli {

namespace {

std::string timing_path(const std::string& results) { return beside(results, ".timing.csv"); }
std::string linearized_path(const std::string& results) {
  return beside(results, ".linearized.csv");
}
std::string design_path(const std::string& results) { return beside(results, ".design.csv"); }

// Model kind dh: the measured test error beside the linearized identification's prediction.
std::string linearized_table(const std::vector<IterationRecord>& records) {
  std::string s = "rep,iteration,n_train,position_mm,predicted_mm,predicted_rms_mm\n";
  for (const auto& r : records)
    if (r.iteration > 0)
      s += fmt::format("{},{},{},{:.17g},{:.17g},{:.17g}\n", r.repetition, r.iteration, r.n_train,
                       r.errors.position_mm, r.predicted_mm, r.predicted_rms_mm);
  return s;
}

// Method auto: the regime each batch was chosen in and the lack of fit behind it.
std::string design_table(const std::vector<IterationRecord>& records) {
  std::string s = "rep,iteration,n_train,regime,lack_of_fit_position,lack_of_fit_rotation\n";
  for (const auto& r : records)
    if (r.iteration > 0)
      s += fmt::format("{},{},{},{},{:.17g},{:.17g}\n", r.repetition, r.iteration, r.n_train,
                       r.design_regime, r.lack_of_fit_position, r.lack_of_fit_rotation);
  return s;
}

void print_table(const std::vector<IterationRecord>& records) {
  fmt::print("{:>9} {:>8} {:>22} {:>22} {:>22} {:>12} {:>9}\n", "iteration", "n_train",
             "position [mm]", "angular [rad]", "geodesic [deg]", "travel [deg]", "time [s]");
  for (const auto& s : summarize(records))
    fmt::print(
        "{:>9} {:>8} {:>12.3f} ± {:<7.3f} {:>12.5f} ± {:<7.5f} {:>12.3f} ± {:<7.3f} {:>12.0f} "
        "{:>9.2f}\n",
        s.iteration, s.n_train, s.mean.position_mm, s.sem.position_mm, s.mean.angular_rad,
        s.sem.angular_rad, s.mean.geodesic_deg, s.sem.geodesic_deg, s.travel_deg, s.seconds_total);
}

}  // namespace

void register_calib_commands(CLI::App& app, std::vector<Command>& out) {
  auto* c = app.add_subcommand("calibrate",
                               "Active-learning calibration of a simulated robot (thesis §4.5)");
  // The calibration settings come from the settings table; the robots, the scenario and
  // the output are this command's own.
  struct Opts {
    std::string true_robot, scenario, out, report;
    RobotOption robot;
    ReplayOptions replay;
  };
  auto o = std::make_shared<Opts>();
  CLI::Option* true_robot = nullptr;
  auto settings = std::make_shared<SettingOptions>(
      c, std::map<std::string, std::function<void()>>{
             {"--noise-pos",
              [&] {
                add_robot_option(c, o->robot, "nominal robot (pretraining)");
                true_robot =
                    c->add_option(
                         "--true-robot", o->true_robot,
                         "the robot that is measured (default: the nominal robot, as the thesis)")
                        ->check(CLI::ExistingFile);
              }},
             {"--model-kind", [&] {
                c->add_option("--scenario", o->scenario,
                              "scenario file (data/scenarios/*.toml): nominal robot, true robot's "
                              "errors and noise in one place")
                    ->check(CLI::ExistingFile)
                    ->excludes(true_robot)
                    ->excludes("--gravity")
                    ->excludes("--noise-pos")
                    ->excludes("--noise-rot")
                    ->excludes("--robot");
              }}});
  c->add_option("--out", o->out,
                "results CSV (timings go to <name>.timing.csv beside it; model kind dh: the "
                "linearized prediction to <name>.linearized.csv; method auto: each batch's "
                "design regime to <name>.design.csv; --replay or a scenario with a cell: target "
                "errors per batch, the regime in a column, the timing file only, and with "
                "--replay the rows each repetition held out in <name>.split.csv)")
      ->required();
  add_report_option(c, o->report);
  add_replay_options(c, o->replay);
  c->get_option("--replay")->excludes("--scenario")->excludes("--true-robot");
  c->get_option("--report")->excludes("--replay");
  out.push_back(
      {c, [=] {
         const RunSettings s = settings->settings();
         CalibrationConfig cfg = calibration_config(s);
         if (!o->replay.in.measurements.empty()) {
           // A replay identifies the arm from the log's rows: model kind dh by default.
           if (settings->option("--model-kind")->count() == 0) cfg.model.kind = ModelKind::Dh;
           validate_selection_naming_flags(cfg);
           return replay_calibration(cfg, o->robot, o->replay, o->out);
         }
         for (const char* flag : {"--cell", "--test-fraction", "--length-unit"})
           if (c->get_option(flag)->count() > 0)
             throw ConfigError(std::string(flag) + " is an option of --replay");
         cfg.selection.query.minimizer =
             minimizer_for_option(s.optimizer, cfg.selection.query.direct_mode);
         std::optional<Scenario> scenario;
         if (!o->scenario.empty()) {
           scenario = load_scenario(o->scenario);
           cfg.noise = scenario->noise;
         }
         if (scenario && scenario->cell) {
           if (!o->report.empty())
             throw ConfigError("--report is not written for a scenario with a cell yet");
           // A cell measures target rows: the arm identified through it, dh by default.
           if (settings->option("--model-kind")->count() == 0) cfg.model.kind = ModelKind::Dh;
           validate_selection_naming_flags(cfg);
           return simulated_cell_calibration(cfg, *scenario, o->replay.reject_sigma, o->out);
         }
         if (c->get_option("--reject-sigma")->count() > 0)
           throw ConfigError("--reject-sigma is an option of --replay and of a scenario's cell");
         validate_naming_flags(cfg);
         const DhChain nominal = scenario ? scenario->nominal : load_robot_or_default(o->robot);
         const TrueRobot truth = scenario ? scenario->true_robot()
                                 : o->true_robot.empty()
                                     ? nominal
                                     : load_robot_file(o->true_robot, o->robot).chain;
         Progress bar("calibrate");
         const auto records =
             run_calibration(cfg, nominal, truth, [&](const CalibrationProgress& p) {
               const double per_rep = 1.0 / p.repetitions, per_it = per_rep / (p.iterations + 1);
               double f = p.repetition * per_rep + p.iteration * per_it;
               if (p.epochs > 0) f += per_it * double(p.epoch) / p.epochs;
               bar.update(
                   std::min(f, 0.999),
                   fmt::format("rep {}/{} iteration {}/{} {} {}", p.repetition + 1, p.repetitions,
                               p.iteration, p.iterations, p.stage,
                               p.epochs ? fmt::format("epoch {}/{}", p.epoch, p.epochs) : ""));
             });
         bar.done();
         const CellKey key = results_key(
             cfg, scenario ? std::filesystem::path(o->scenario).stem().string() : "none");
         write_file_atomically(o->out, results_header() + results_rows(key, records));
         write_file_atomically(timing_path(o->out), timing_header() + timing_rows(key, records));
         const bool dh = cfg.model.kind == ModelKind::Dh;
         if (dh) write_file_atomically(linearized_path(o->out), linearized_table(records));
         const bool robust = cfg.selection.method == Method::Auto;
         if (robust) write_file_atomically(design_path(o->out), design_table(records));
         fmt::print(
             "{} {} calibration, model {}{}, preset {}, {}, {} repetition(s); mean ± SEM on {} "
             "test poses:\n",
             key.method, key.mode, key.model, scenario ? ", scenario " + scenario->name : "",
             s.preset, key.batch ? fmt::format("batch {}", key.batch) : "pose-count schedule",
             cfg.schedule.repetitions, cfg.schedule.test_size);
         print_table(records);
         for (const auto& r : records)
           if (!r.stopped_by.empty())
             fmt::print(
                 "repetition {}: stopped by the {} rule after iteration {} ({} poses trained "
                 "on{}); true test error {:.3f} mm\n",
                 r.repetition, r.stopped_by, r.iteration, r.n_train,
                 std::isnan(r.validation_mm)
                     ? ""
                     : fmt::format(", held-out error {:.3f} mm", r.validation_mm),
                 r.errors.position_mm);
         fmt::print("wrote {} and {}{}{}\n", o->out, timing_path(o->out),
                    dh ? " (and the linearized prediction: " + linearized_path(o->out) + ")" : "",
                    robust ? " (and each batch's design regime: " + design_path(o->out) + ")" : "");
         if (!o->report.empty()) {
           ReportInputs in;
           in.robot_name = nominal.name();
           in.seed = std::to_string(cfg.schedule.seed);
           in.results = parse_results(read_file(o->out), o->out);
           write_report(o->report, in);
         }
         return 0;
       }});
  register_experiment_commands(app, out);
}

}  // namespace alcal::cli
