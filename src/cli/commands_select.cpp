// alcal select
#include <fmt/core.h>

#include <fstream>
#include <memory>
#include <optional>
#include <set>
#include <sstream>

#include "alcal/calib/calibration.hpp"
#include "alcal/core/error.hpp"
#include "alcal/io/csv.hpp"
#include "alcal/io/robot_file.hpp"
#include "alcal/io/sensor_cell_file.hpp"
#include "alcal/select/batch.hpp"
#include "alcal/select/query_selector.hpp"
#include "cli_common.hpp"
#include "measurement_commands.hpp"
#include "setting_options.hpp"

namespace alcal::cli {

namespace {

// What auto's batch was chosen by, for standard error. In the prior regime there is no
// lack of fit to give: nothing measured, too few for the parameters, or no kinematics.
std::string regime_note(const RobustDesignPlan& plan, const char* measured, bool rotation) {
  const std::string head =
      fmt::format("select: auto chose the batch in the {} regime", to_string(plan.regime));
  if (plan.regime == DesignRegime::Prior)
    return head + fmt::format(
                      " (kernel herding: no lack of fit to test, for want of measured {} beyond "
                      "the parameters or of a kinematic model)",
                      measured);
  std::string fit = fmt::format("position {:.3g}", plan.fit.position);
  if (rotation) fit += fmt::format(", rotation {:.3g}", plan.fit.rotation);
  return head + fmt::format(" (lack of fit of the measured {}, 1 = the noise: {})", measured, fit);
}

// Whether a pool file is a measurement log rather than a configuration list: by its header.
bool is_measurement_log(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::set<std::string> columns;
  std::stringstream header(line);
  for (std::string name; std::getline(header, name, ',');) {
    while (!name.empty() && (name.back() == '\r' || name.back() == ' ')) name.pop_back();
    columns.insert(name);
  }
  for (const char* id : {"target", "config", "station", "sigma_mm"})
    if (columns.count(id)) return true;
  return columns.count("x") && !columns.count("qx");
}

// select --pool LOG: the log's configurations are the candidates, the picks their config
// ids; the design selectors linearize the measurement model at --robot and --cell.
int select_from_log(const CalibrationConfig& cfg, const RobotOption& robot_option,
                    const std::string& pool_path, const std::string& labeled_path,
                    const std::string& cell_path, const std::string& length_unit,
                    const std::string& model_path, long k, const std::string& out) {
  const RobotSource robot = load_robot_file(robot_option.path, robot_option);
  MeasurementOptions mo;
  mo.measurements = pool_path;
  mo.length_unit = length_unit;
  const MeasurementFile log = read_measurement_option(mo, robot);
  std::optional<MeasurementFile> labeled;
  if (!labeled_path.empty()) {
    mo.measurements = labeled_path;
    labeled = read_measurement_option(mo, robot);
  }
  SensorCell cell;
  if (!cell_path.empty()) cell = load_sensor_cell(cell_path);
  cell = complete_cell(cell, log.set, cell_path.empty() ? "the cell" : cell_path);
  // Without --cell, the frames the measured rows put the robot in (the robot as given): at
  // the identity the rows are metres off, and the design's Jacobian and auto's lack of fit
  // would be those of a cell that is not there.
  if (cell_path.empty() && labeled) {
    CellIdentificationOptions hold;
    hold.hold_kinematics = true;
    cell = identify_with_cell(robot.chain, labeled->set, cell, hold).cell;
    fmt::print(stderr,
               "select: no --cell: the sensor frame and targets fitted to --labeled's rows, the "
               "robot as given\n");
  }
  std::optional<Model> model;
  if (!model_path.empty()) model = load_model_option(model_path, robot_option, false);
  if (needs_model(cfg.selection.method) && !model)
    throw ConfigError(to_string(cfg.selection.method) + " needs a model (--model)");
  if (cfg.selection.method == Method::Igs)
    throw ConfigError("igs labels each pick while selecting: not from a recorded log");
  // The candidates: every configuration of the log that is not already measured.
  const std::vector<int> ids =
      labeled ? unmeasured_configurations(log.set, labeled->set) : configuration_ids(log.set);
  if (ids.empty()) throw ConfigError("--pool " + pool_path + ": every configuration is measured");
  std::optional<Pool> pool;
  pool.emplace(configuration_joints(log.set, ids));
  const JacobianFeatureOptions& jf = cfg.selection.design.jacobian;
  // Where the log states no σ: --noise-pos/--noise-rot, else the design's default.
  MeasurementDesign design =
      design_like(log.set, cfg.noise.position_mm > 0 ? cfg.noise.position_mm : jf.position_sigma_mm,
                  cfg.noise.rotation_deg > 0 ? cfg.noise.rotation_deg * 3.14159265358979323846 / 180
                                             : jf.rotation_sigma_rad);
  design.chain = &robot.chain;
  design.cell = &cell;
  design.measured = labeled ? &labeled->set : nullptr;
  const Eigen::MatrixXd TQ =
      labeled ? configuration_joints(labeled->set, configuration_ids(labeled->set))
              : Eigen::MatrixXd(robot.chain.dof(), 0);
  SelectionInputs in;
  in.labeled_Q = &TQ;
  in.measurements = &design;
  if (model) in.model = &*model;
  Rng rng(cfg.schedule.seed);
  CalibrationConfig c = cfg;
  c.noise = {};  // the log's own σ, or the design's
  c.selection.design.jacobian.position_sigma_mm = design.position_sigma_mm;
  c.selection.design.jacobian.rotation_sigma_rad = design.rotation_sigma_rad;
  const Selection s =
      select_batch(c, robot.chain, pool, in, cfg.selection.method, Eigen::Index(k), rng);
  std::vector<int> picked;
  for (Eigen::Index i : s.indices) picked.push_back(ids[std::size_t(i)]);
  write_output(out, format_picked_configurations(picked, s.Q));
  if (s.plan) fmt::print(stderr, "{}\n", regime_note(*s.plan, "rows", false));
  return 0;
}

}  // namespace

void register_select_commands(CLI::App& app, std::vector<Command>& out) {
  auto* c = app.add_subcommand(
      "select", "Choose the next configurations to measure (pool or query-synthesis mode)");
  // The selection settings come from the settings table (as `alcal calibrate` takes
  // them); the inputs, the batch size and the output are this command's own.
  struct Opts {
    std::string pool, labeled, model, labels, true_robot, out, order = "pick", cell;
    std::string length_unit;
    RobotOption robot;
    long k = 0;
    bool clamp = false;
  };
  auto o = std::make_shared<Opts>();
  c->add_option("--k", o->k, "batch size")->required()->check(CLI::Range(1L, 100000000L));
  c->add_option("--pool", o->pool,
                "pool of candidate configurations (CSV, q0..q6); pool mode. A measurement log "
                "(a target, config, station or sigma_mm column, or x,y,z without a quaternion) "
                "is a pool of its configurations: the picks are its config ids")
      ->check(CLI::ExistingFile);
  c->add_option("--labeled", o->labeled,
                "labeled set T measured so far (CSV; with a measurement log as the pool, a "
                "measurement CSV of the same cell); omitted: T is empty")
      ->check(CLI::ExistingFile);
  c->add_option("--cell", o->cell,
                "with a measurement log as the pool: the current cell estimate (TOML, e.g. from "
                "identify --cell-out); omitted: fitted to --labeled's rows with the robot as "
                "given, or without them unknown")
      ->check(CLI::ExistingFile);
  c->add_option("--length-unit", o->length_unit,
                "with a measurement log as the pool: its length unit (and --labeled's), mm, m or "
                "in (default mm)");
  c->add_option("--model", o->model,
                "current model (.alm); needed by igs, mcd and the grad, last and combined "
                "features")
      ->check(CLI::ExistingFile);
  c->add_option("--labels", o->labels,
                "measured poses of every pool row (labeled CSV in pool order): iGS's labeler")
      ->check(CLI::ExistingFile);
  add_robot_option(c, o->robot,
                   "robot description (joint limits; the labeler unless --true-robot or --labels; "
                   "the DH model the jacobian features linearize)");
  c->add_option("--true-robot", o->true_robot, "robot that labels iGS's picks in simulation")
      ->check(CLI::ExistingFile);
  c->add_option("--order", o->order,
                "row order of picks.csv: pick (selection order) | route (a short route from the "
                "last --labeled row)")
      ->capture_default_str();
  c->add_flag("--clamp", o->clamp,
              "clamp input angles outside the limits instead of rejecting them");
  c->add_option("--out", o->out,
                "picks CSV: index (pool mode), q0..q6 [deg], and for igs the labels obtained")
      ->required();
  auto settings = std::make_shared<SettingOptions>(
      c, std::map<std::string, std::function<void()>>{},
      std::set<std::string>{"--method", "--features", "--sketch-dim", "--exchange", "--ridge",
                            "--bait-targets", "--mode", "--seed", "--noise-pos", "--noise-rot",
                            "--evals", "--seconds", "--optimizer", "--normalize", "--diverse-m",
                            "--uncertainty-weight", "--movement-penalty", "--threads"});
  settings->option("--seed")->required()->default_str("");  // reproducible: always given
  out.push_back(
      {c, [=] {
         const RunSettings run = settings->settings();
         CalibrationConfig cfg = calibration_config(run);
         SelectionSettings& sel = cfg.selection;
         sel.query.minimizer = minimizer_for_option(run.optimizer, sel.query.direct_mode);
         validate_selection_naming_flags(cfg);
         const Method method = sel.method;
         const std::string features = to_string(sel.design.features);
         const bool pool_mode = sel.mode == SelectionMode::Pool;
         if (pool_mode && !o->pool.empty() && is_measurement_log(o->pool)) {
           if (o->order != "pick" || o->clamp || !o->labels.empty() || !o->true_robot.empty())
             throw ConfigError(
                 "--order route, --clamp, --labels and --true-robot are not for a measurement "
                 "log as the --pool (" +
                 o->pool + ")");
           return select_from_log(cfg, o->robot, o->pool, o->labeled, o->cell,
                                  o->length_unit.empty() ? "mm" : o->length_unit, o->model, o->k,
                                  o->out);
         }
         if (!o->cell.empty()) throw ConfigError("--cell is for a measurement log as the --pool");
         if (!o->length_unit.empty())
           throw ConfigError("--length-unit is for a measurement log as the --pool");
         const DhChain robot = load_robot_or_default(o->robot);
         Dataset T;
         if (!o->labeled.empty())
           T = read_clampable_dataset(o->labeled, robot,
                                      {.require_labels = true, .clamp = o->clamp});
         std::optional<Model> model;
         if (!o->model.empty()) model = load_model_option(o->model, o->robot, false);
         if (needs_model(method) && !model)
           throw ConfigError(to_string(method) + " needs a model (--model)");
         const FeatureMap f = sel.design.features;
         const bool network_features =
             f == FeatureMap::Grad || f == FeatureMap::Last || f == FeatureMap::Combined;
         if (network_features && !model)
           throw ConfigError("--features " + features + " needs the network: --model");
         if (f == FeatureMap::Combined && !model->base)
           throw ConfigError("--features combined needs a hybrid --model (" + o->model +
                             " is a plain network)");
         if (model && model->joints() != robot.dof())
           throw ConfigError("--model " + o->model + " takes " + std::to_string(model->joints()) +
                             " joints, the robot has " + std::to_string(robot.dof()));
         Rng rng(cfg.schedule.seed);
         std::unique_ptr<Labeler> labeler;
         Dataset pool_data;
         if (pool_mode) {
           if (o->pool.empty()) throw ConfigError("--mode pool needs --pool");
           pool_data = read_clampable_dataset(o->pool, robot, {.clamp = o->clamp});
         } else if (!o->pool.empty()) {
           throw ConfigError(
               "--pool is for --mode pool; query mode synthesizes configurations in the joint box");
         }
         if (!o->labels.empty()) {
           if (!pool_mode) throw ConfigError("--labels labels pool rows; it needs --mode pool");
           const Dataset L = read_clampable_dataset(o->labels, robot,
                                                    {.require_labels = true, .clamp = o->clamp});
           if (L.size() != pool_data.size() || (L.Q - pool_data.Q).cwiseAbs().maxCoeff() > 1e-9)
             throw ConfigError("--labels " + o->labels + " does not match the pool " + o->pool +
                               " (it must list the same configurations in the same order)");
           labeler = std::make_unique<TableLabeler>(L.Y);
         } else {
           labeler = std::make_unique<SimulatedLabeler>(
               o->true_robot.empty() ? robot : load_robot_file(o->true_robot, o->robot).chain,
               cfg.noise, rng.fork(1).key());
         }
         // maxdet and bait linearize --robot: the current estimate (e.g. an identified robot).
         const SelectionInputs in{T.size() ? &T.Q : nullptr, T.size() ? &T.Y : nullptr,
                                  model ? &*model : nullptr, labeler.get(), &robot};
         std::optional<Pool> pool;
         if (pool_mode) pool.emplace(pool_data.Q);
         Selection s = select_batch(cfg, robot, pool, in, method, o->k, rng);
         if (o->order != "pick" && o->order != "route")
           throw ConfigError("--order: unknown value '" + o->order + "' (valid: pick, route)");
         if (o->order == "route") {
           const Eigen::VectorXd last =
               T.size() ? Eigen::VectorXd(T.Q.col(T.size() - 1)) : Eigen::VectorXd();
           s = along_short_route(std::move(s), T.size() ? &last : nullptr);
         }
         const double kDegPerRad = 180.0 / 3.14159265358979323846;
         std::vector<std::string> header;
         if (pool_mode) header.push_back("index");
         for (auto& h : config_columns(robot.dof())) header.push_back(h);
         const bool with_labels = s.Y.cols() == s.Q.cols() && s.Y.rows() == 7;
         if (with_labels)
           for (auto& h : pose_columns()) header.push_back(h);
         Eigen::MatrixXd values(Eigen::Index(header.size()), s.Q.cols());
         for (Eigen::Index c = 0; c < s.Q.cols(); ++c) {
           Eigen::Index r = 0;
           if (pool_mode) values(r++, c) = double(s.indices[std::size_t(c)]);
           values.block(r, c, robot.dof(), 1) = s.Q.col(c) * kDegPerRad;
           if (with_labels) values.block(r + robot.dof(), c, 7, 1) = s.Y.col(c);
         }
         write_output(o->out, format_csv(header, values));
         if (s.plan)  // on standard error: the picks may go to standard output
           fmt::print(stderr, "{}\n", regime_note(*s.plan, "poses", true));
         return 0;
       }});
}

}  // namespace alcal::cli
