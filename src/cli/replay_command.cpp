#include "replay_command.hpp"

#include <fmt/core.h>

#include <functional>
#include <set>

#include "alcal/calib/replay.hpp"
#include "alcal/core/atomic_file.hpp"
#include "alcal/core/error.hpp"
#include "alcal/io/exact_number.hpp"
#include "alcal/io/sensor_cell_file.hpp"
#include "alcal/io/settings_table.hpp"
#include "alcal/select/method_registry.hpp"

namespace alcal::cli {

void add_replay_options(CLI::App* c, ReplayOptions& o) {
  c->add_option("--replay", o.in.measurements,
                "run the loop on a recorded measurement CSV (the log's configurations split into "
                "a test set and a pool; each pick's rows looked up; model kind dh by default, "
                "or hybrid)")
      ->check(CLI::ExistingFile);
  c->add_option("--cell", o.in.cell,
                "with --replay: the cell file (TOML); omitted: the sensor frame and every "
                "target offset unknown")
      ->check(CLI::ExistingFile);
  c->add_option("--length-unit", o.in.length_unit, "with --replay: mm, m or in")
      ->capture_default_str();
  c->add_option("--test-fraction", o.test_fraction,
                "with --replay: the fraction of the log's configurations held out for testing "
                "(strictly between 0 and 1)")
      ->capture_default_str();
  c->add_option(
       "--reject-sigma", o.reject_sigma,
       "with --replay or a scenario with a cell: each fit drops rows beyond this many sigma (0 "
       "keeps every row; else >= 1)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
}

namespace {

std::string replay_table(const std::vector<ReplayRecord>& records, const std::string& method) {
  std::string s =
      "method,rep,iteration,poses,rows,rejected,rank,parameters,test_rows,mean_mm,rms_mm,p95_mm,"
      "max_mm,mean_deg,p95_deg,max_deg,regime,lack_of_fit\n";
  for (const ReplayRecord& r : records)
    s += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", method,
                     r.repetition, r.iteration, r.poses, r.rows, r.rejected, r.rank, r.parameters,
                     r.test.n, exact_number(r.test.mean_mm), exact_number(r.test.rms_mm),
                     exact_number(r.test.p95_mm), exact_number(r.test.max_mm),
                     exact_number(r.test.mean_deg), exact_number(r.test.p95_deg),
                     exact_number(r.test.max_deg), r.design_regime, exact_number(r.lack_of_fit));
  return s;
}

std::string replay_timing(const std::vector<ReplayRecord>& records) {
  std::string s = "rep,iteration,poses,seconds_select,seconds_fit\n";
  for (const ReplayRecord& r : records)
    s += fmt::format("{},{},{},{:.6f},{:.6f}\n", r.repetition, r.iteration, r.poses,
                     r.seconds_select, r.seconds_fit);
  return s;
}

// Which rows of the log each repetition held out: one line per row and repetition.
std::string replay_split_table(const MeasurementSet& m, const CalibrationConfig& c,
                               double test_fraction) {
  std::string s = "rep,line,config,set\n";
  for (int rep = 0; rep < c.schedule.repetitions; ++rep) {
    const ReplaySplit split = replay_split(m, test_fraction, c.schedule.seed, rep);
    const std::set<int> test(split.test.begin(), split.test.end());
    for (Eigen::Index r = 0; r < m.size(); ++r)
      s += fmt::format("{},{},{},{}\n", rep, m.line[std::size_t(r)], m.config[std::size_t(r)],
                       test.count(m.config[std::size_t(r)]) ? "test" : "pool");
  }
  return s;
}

// run() with its progress bar; a FieldError of the library rethrown naming the flag.
std::vector<ReplayRecord> run_with_progress(
    const char* what, const std::function<std::vector<ReplayRecord>(const ReplayCallback&)>& run) {
  Progress bar(what);
  std::vector<ReplayRecord> records;
  try {
    records = run([&](const ReplayProgress& p) {
      bar.update(double(p.repetition * p.iterations + p.iteration - 1) /
                     double(p.repetitions * p.iterations),
                 fmt::format("rep {}/{} batch {}/{}", p.repetition + 1, p.repetitions, p.iteration,
                             p.iterations));
    });
  } catch (const FieldError& e) {
    // The library names its fields; the command line names its flags.
    const std::string& field = e.field();
    if (field == "replay.test_fraction") throw ConfigError("--test-fraction" + e.detail());
    if (field == "selection.mode") throw ConfigError("--mode" + e.detail());
    if (field == "model.kind") throw ConfigError("--model-kind" + e.detail());
    if (field == "selection.method") throw ConfigError("--method" + e.detail());
    if (field == "schedule.pose_counts") throw ConfigError("--pose-counts" + e.detail());
    if (field == "schedule.batch") throw ConfigError("--batch" + e.detail());
    if (const SettingRow* row = setting_by_field(field); row && *row->flag)
      throw ConfigError(row->flag + e.detail());
    throw;
  }
  bar.done();
  return records;
}

// The results and timing files, then the summary table.
void write_row_results(const std::vector<ReplayRecord>& records, const CalibrationConfig& c,
                       const std::string& out) {
  write_file_atomically(out, replay_table(records, to_string(c.selection.method)));
  write_file_atomically(beside(out, ".timing.csv"), replay_timing(records));
  fmt::print("{:>9} {:>8} {:>22}\n", "iteration", "poses", "target error [mm]");
  for (const ReplaySummary& s : summarize(records))
    fmt::print("{:>9} {:>8} {:>12.4f} ± {:<7.4f}\n", s.iteration, s.poses, s.mean_mm, s.sem_mm);
}

ReplaySettings row_settings(double reject_sigma) {
  ReplaySettings settings;
  if (reject_sigma > 0 && reject_sigma < 1) throw ConfigError("--reject-sigma must be 0 or >= 1");
  settings.identification.reject_sigma = reject_sigma;
  return settings;
}

}  // namespace

int replay_calibration(const CalibrationConfig& c, const RobotOption& robot_option,
                       const ReplayOptions& o, const std::string& out) {
  const RobotSource robot = load_robot_file(robot_option.path, robot_option);
  const MeasurementFile f = read_measurement_option(o.in, robot);
  SensorCell cell;
  if (!o.in.cell.empty()) cell = load_sensor_cell(o.in.cell);
  ReplaySettings settings = row_settings(o.reject_sigma);
  settings.test_fraction = o.test_fraction;
  settings.identification.link_names = link_names(robot);
  const auto records = run_with_progress("replay", [&](const ReplayCallback& progress) {
    return run_replay(c, settings, robot.chain, f.set, cell, progress);
  });
  write_file_atomically(beside(out, ".split.csv"), replay_split_table(f.set, c, o.test_fraction));
  fmt::print(
      "{} replay of {} ({} configurations, {} {} rows), test fraction {}, {} repetition(s); "
      "mean ± SEM of the test rows' mean target error:\n",
      to_string(c.selection.method), o.in.measurements, configuration_ids(f.set).size(),
      f.set.size(), target_kind_name(f.set.kind), o.test_fraction, c.schedule.repetitions);
  write_row_results(records, c, out);
  fmt::print("wrote {}, {} and the split: {}\n", out, beside(out, ".timing.csv"),
             beside(out, ".split.csv"));
  return 0;
}

int simulated_cell_calibration(const CalibrationConfig& c, const Scenario& scenario,
                               double reject_sigma, const std::string& out) {
  const ReplaySettings settings = row_settings(reject_sigma);
  const TrueRobot truth = scenario.true_robot();
  const auto records = run_with_progress("calibrate", [&](const ReplayCallback& progress) {
    return run_simulated_cell(c, settings, scenario.nominal, truth, *scenario.cell, scenario.sensor,
                              progress);
  });
  fmt::print(
      "{} calibration through the simulated cell of scenario {} ({} target(s)), model {}, {} "
      "repetition(s); mean ± SEM of the mean target error on {} noise-free test "
      "configurations:\n",
      to_string(c.selection.method), scenario.name, scenario.cell->targets.size(),
      to_string(c.model.kind), c.schedule.repetitions, c.schedule.test_size);
  write_row_results(records, c, out);
  fmt::print("wrote {} and {}\n", out, beside(out, ".timing.csv"));
  return 0;
}

}  // namespace alcal::cli
