// alcal calibrate | experiment | merge
#include <fmt/core.h>

#include <cmath>
#include <filesystem>
#include <optional>

#include "alcal/core/atomic_file.hpp"
#include "alcal/core/error.hpp"
#include "alcal/io/results_file.hpp"
#include "alcal/io/robot_file.hpp"
#include "alcal/io/scenario_file.hpp"
#include "cli_common.hpp"
#include "experiment_command.hpp"

namespace alcal::cli {

namespace {

std::string timing_path(const std::string& results) {
  const std::filesystem::path p(results);
  return (p.parent_path() / (p.stem().string() + ".timing.csv")).string();
}

std::string linearized_path(const std::string& results) {
  const std::filesystem::path p(results);
  return (p.parent_path() / (p.stem().string() + ".linearized.csv")).string();
}

// Model kind dh: the measured test error beside the linearized identification's prediction.
std::string linearized_table(const std::vector<IterationRecord>& records) {
  std::string s = "rep,iteration,n_train,position_mm,predicted_mm,predicted_rms_mm\n";
  for (const auto& r : records)
    if (r.iteration > 0)
      s += fmt::format("{},{},{},{:.17g},{:.17g},{:.17g}\n", r.repetition, r.iteration, r.n_train,
                       r.errors.position_mm, r.predicted_mm, r.predicted_rms_mm);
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
  struct Opts {
    std::string preset = "default", method = "gsx", mode = "pool", true_robot, optimizer = "direct",
                out;
    RobotOption robot;
    std::string scenario, model_kind = "mlp", hybrid_base = "identified", features = "auto";
    std::vector<long> pose_counts;
    long batch = 250, pool = 20000, evals = kQueryEvaluations, diverse_m = 0;
    double uncertainty_weight = 1.0, movement_penalty = 0, design_ridge = 1e-3;
    long bait_targets = 2000, sketch_dim = 512;
    bool exchange = false;
    int iterations = 5, reps = 1, threads = 1;
    double seconds = 0;
    std::uint64_t seed = 1;
    bool normalize = false, route = false;
    StoppingRules stopping;
    MeasurementNoise noise;
    PresetOverrides overrides;
  };
  auto o = std::make_shared<Opts>();
  c->add_option("--preset", o->preset, "thesis | thesis-as-reported | default")
      ->capture_default_str();
  c->add_option("--method", o->method,
                "random | gsx | igs | mcd | mcd-diverse | maxdet | bait | lcmd")
      ->capture_default_str();
  c->add_option("--features", o->features,
                "maxdet, bait, lcmd: feature map, auto | jacobian (the identified DH model's pose "
                "Jacobian; dh, hybrid; auto there) | grad (the network's sketched parameter "
                "gradients; mlp, hybrid; auto for mlp) | last (its last hidden layer) | combined "
                "(jacobian and grad; hybrid)")
      ->capture_default_str();
  c->add_option("--sketch-dim", o->sketch_dim, "grad, combined: sketch dimension p")
      ->capture_default_str();
  c->add_flag("--exchange", o->exchange,
              "maxdet, bait: improve each greedy batch by exchanges (Fedorov) until none helps");
  c->add_option("--ridge", o->design_ridge,
                "maxdet, bait: prior precision, relative to one candidate's information")
      ->capture_default_str();
  c->add_option("--bait-targets", o->bait_targets,
                "bait: pool points whose mean predicted variance it reduces (0: all)")
      ->capture_default_str();
  c->add_option("--mode", o->mode, "pool | query")->capture_default_str();
  c->add_option("--batch", o->batch, "configurations measured per iteration (k)")
      ->capture_default_str();
  c->add_option("--iterations", o->iterations, "iterations")->capture_default_str();
  c->add_option("--pool-size", o->pool, "pool size (pool mode)")->capture_default_str();
  c->add_option("--reps", o->reps, "repetitions (seeds s, s+1, ...)")->capture_default_str();
  c->add_option("--seed", o->seed, "random seed")->capture_default_str();
  add_robot_option(c, o->robot, "nominal robot (pretraining)");
  auto* true_robot =
      c->add_option("--true-robot", o->true_robot,
                    "the robot that is measured (default: the nominal robot, as the thesis)")
          ->check(CLI::ExistingFile);
  auto* noise_pos =
      c->add_option("--noise-pos", o->noise.position_mm, "measurement noise on position [mm]")
          ->check(CLI::NonNegativeNumber);
  auto* noise_rot =
      c->add_option("--noise-rot", o->noise.rotation_deg, "measurement noise on orientation [deg]")
          ->check(CLI::NonNegativeNumber);
  c->add_option("--scenario", o->scenario,
                "scenario file (data/scenarios/*.toml): nominal robot, true robot's errors and "
                "noise in one place")
      ->check(CLI::ExistingFile)
      ->excludes(true_robot)
      ->excludes(noise_pos)
      ->excludes(noise_rot)
      ->excludes("--robot");
  c->add_option("--model-kind", o->model_kind,
                "mlp (the thesis) | hybrid (network corrects a DH model) | dh (DH identification)")
      ->capture_default_str();
  c->add_option("--hybrid-base", o->hybrid_base,
                "hybrid: the DH model corrected: identified | nominal")
      ->capture_default_str();
  c->add_option(
       "--pose-counts", o->pose_counts,
       "measured poses after each iteration, e.g. 25,50,100,250 (replaces --batch/--iterations)")
      ->delimiter(',');
  c->add_option("--evals", o->evals, "query mode: DIRECT evaluations per pick")
      ->capture_default_str();
  c->add_option("--seconds", o->seconds,
                "query mode: DIRECT seconds per pick instead (not reproducible)")
      ->check(CLI::PositiveNumber);
  c->add_option("--optimizer", o->optimizer,
                "direct | direct-l | nlopt-orig-direct | nlopt-orig-direct-l")
      ->capture_default_str();
  c->add_flag("--normalize", o->normalize,
              "selector distances on joints normalized by their range");
  c->add_flag("--route", o->route,
              "measure each batch along a short route (less joint travel) instead of pick order");
  c->add_option("--diverse-m", o->diverse_m,
                "mcd-diverse: candidates (the m most uncertain; default 5 x batch)")
      ->check(CLI::NonNegativeNumber);
  c->add_option("--uncertainty-weight", o->uncertainty_weight,
                "mcd-diverse: exponent w in min-distance * u^w")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  c->add_option("--movement-penalty", o->movement_penalty,
                "cost-sensitive selection: utility - lambda * ||dq|| [per rad]")
      ->check(CLI::NonNegativeNumber);
  c->add_option("--max-poses", o->stopping.max_poses, "stop once this many poses are measured")
      ->check(CLI::NonNegativeNumber);
  c->add_option("--target-mm", o->stopping.target_mm,
                "stop when the error on held-out measured poses is <= this [mm]")
      ->check(CLI::NonNegativeNumber);
  c->add_option("--plateau", o->stopping.plateau_percent,
                "stop when the held-out error improved by less than this [%] ...")
      ->check(CLI::NonNegativeNumber);
  c->add_option("--plateau-batches", o->stopping.plateau_batches,
                "... over the last this many batches")
      ->check(CLI::NonNegativeNumber);
  c->add_option("--uncertainty-below", o->stopping.uncertainty_below,
                "stop when McD's mean pool uncertainty is below this")
      ->check(CLI::NonNegativeNumber);
  c->add_option("--pretrain-samples", o->overrides.pretrain_samples,
                "override the preset's pretraining set size")
      ->check(CLI::Range(1, 100000000));
  c->add_option("--pretrain-epochs", o->overrides.pretrain_epochs,
                "override the preset's pretraining epochs")
      ->check(CLI::Range(0, 1000000));
  c->add_option("--train-epochs", o->overrides.train_epochs,
                "override the preset's epochs after each batch")
      ->check(CLI::Range(0, 1000000));
  c->add_option("--replay-ratio", o->overrides.replay_ratio,
                "override the preset's replay of pretraining samples (x |T|; 0 for a robot that is "
                "not the nominal one)")
      ->check(CLI::NonNegativeNumber);
  c->add_option("--train-steps", o->overrides.train_steps,
                "at least this many mini-batch steps after each batch (mlp, hybrid)")
      ->check(CLI::Range(1L, 100000000L));
  c->add_option("--threads", o->threads,
                "threads for selectors and predictions (results do not depend on it)")
      ->check(CLI::Range(1, 256));
  c->add_option("--out", o->out,
                "results CSV (timings go to <name>.timing.csv beside it; model kind dh: the "
                "linearized prediction to "
                "<name>.linearized.csv)")
      ->required();
  out.push_back(
      {c, [=] {
         CalibrationConfig cfg;
         cfg.preset = preset_by_name(o->preset);
         apply(o->overrides, cfg.preset);
         cfg.method = method_from_string(o->method);
         cfg.model_kind = model_kind_from_string(o->model_kind);
         if (o->hybrid_base != "identified" && o->hybrid_base != "nominal")
           throw ConfigError("--hybrid-base: unknown value '" + o->hybrid_base +
                             "' (valid: identified, nominal)");
         cfg.hybrid_on_nominal = o->hybrid_base == "nominal";
         cfg.pose_counts.assign(o->pose_counts.begin(), o->pose_counts.end());
         if (o->mode != "pool" && o->mode != "query")
           throw ConfigError("--mode: unknown value '" + o->mode + "' (valid: pool, query)");
         cfg.query_mode = o->mode == "query";
         cfg.batch = o->batch;
         cfg.iterations = o->iterations;
         cfg.pool_size = o->pool;
         cfg.repetitions = o->reps;
         cfg.seed = o->seed;
         cfg.query_evaluations = o->evals;
         cfg.query_seconds = o->seconds;
         cfg.minimizer = minimizer_by_name(o->optimizer, cfg.direct_mode);
         cfg.normalize_inputs = o->normalize;
         cfg.route_batches = o->route;
         cfg.stopping = o->stopping;
         cfg.diverse_candidates = o->diverse_m;
         cfg.uncertainty_weight = o->uncertainty_weight;
         cfg.movement_penalty = o->movement_penalty;
         try {
           cfg.design.features = feature_map_from_string(o->features);
         } catch (const ConfigError& e) {
           throw ConfigError(std::string("--features: ") + e.what());
         }
         cfg.design.ridge = o->design_ridge;
         cfg.design.bait_targets = o->bait_targets;
         cfg.design.sketch_dim = o->sketch_dim;
         cfg.design.exchange = o->exchange;
         cfg.noise = o->noise;
         cfg.threads = o->threads;
         std::optional<Scenario> scenario;
         if (!o->scenario.empty()) {
           scenario = load_scenario(o->scenario);
           cfg.noise = scenario->noise;
         }
         auto rename = [](const std::string& m) {
           return m == "batch"                 ? "--batch"
                  : m == "iterations"          ? "--iterations"
                  : m == "pool_size"           ? "--pool-size"
                  : m == "repetitions"         ? "--reps"
                  : m == "query_evaluations"   ? "--evals"
                  : m == "pose_counts"         ? "--pose-counts"
                  : m == "method"              ? "--method"
                  : m == "design.ridge"        ? "--ridge"
                  : m == "design.features"     ? "--features"
                  : m == "design.bait_targets" ? "--bait-targets"
                  : m == "design.sketch_dim"   ? "--sketch-dim"
                  : m == "design.exchange"     ? "--exchange"
                                               : "";
         };
         try {
           validate(cfg);
         } catch (const ConfigError& e) {  // name the option, not the struct field
           const std::string msg = e.what(), field = msg.substr(0, msg.find(' '));
           const std::string opt = rename(field);
           throw ConfigError(opt.empty() ? msg : opt + msg.substr(field.size()));
         }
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
         const CellKey key{o->method,
                           o->mode,
                           cfg.pose_counts.empty() ? o->batch : 0,
                           cfg.query_mode ? 0 : o->pool,
                           scenario ? std::filesystem::path(o->scenario).stem().string() : "none",
                           o->model_kind};
         write_file_atomically(o->out, results_header() + results_rows(key, records));
         write_file_atomically(timing_path(o->out), timing_header() + timing_rows(key, records));
         if (cfg.model_kind == ModelKind::Dh)
           write_file_atomically(linearized_path(o->out), linearized_table(records));
         fmt::print(
             "{} {} calibration, model {}{}, preset {}, {}, {} repetition(s); mean ± SEM on {} "
             "test poses:\n",
             o->method, o->mode, o->model_kind, scenario ? ", scenario " + scenario->name : "",
             o->preset,
             cfg.pose_counts.empty() ? fmt::format("batch {}", o->batch) : "pose-count schedule",
             o->reps, cfg.test_size);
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
         fmt::print("wrote {} and {}{}\n", o->out, timing_path(o->out),
                    cfg.model_kind == ModelKind::Dh
                        ? " (and the linearized prediction: " + linearized_path(o->out) + ")"
                        : "");
         return 0;
       }});
  register_experiment_commands(app, out);
}

}  // namespace alcal::cli
