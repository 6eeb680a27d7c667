// alcal train | predict | eval
#include <fmt/core.h>

#include <optional>

#include "alcal/calib/metrics.hpp"
#include "alcal/calib/training.hpp"
#include "alcal/core/error.hpp"
#include "alcal/io/csv.hpp"
#include "alcal/io/robot_file.hpp"
#include "alcal/model/model.hpp"
#include "cli_common.hpp"
#include "measurement_commands.hpp"
#include "report_command.hpp"

namespace alcal::cli {

void register_nn_commands(CLI::App& app, std::vector<Command>& out) {
  {
    auto* c = app.add_subcommand(
        "train", "Train the network on a labeled set (continues from --model when given)");
    struct Opts {
      std::string labeled, model, preset = "default", out, validation, hybrid;
      RobotOption robot;
      MeasurementOptions measured;
      std::uint64_t seed = 1;
      int epochs = -1, batch = -1, patience = 0, threads = 1;
      double lr = -1;
    };
    auto o = std::make_shared<Opts>();
    add_robot_option(c, o->robot);
    auto* labeled =
        c->add_option("--labeled", o->labeled, "labeled set CSV (q0..q6, x,y,z,qw,qx,qy,qz)")
            ->check(CLI::ExistingFile);
    add_measurement_options(
        c, o->measured,
        "with --measurements: the cell the rows are seen through (TOML, e.g. from identify "
        "--cell-out), every block known");
    c->get_option("--measurements")
        ->description(
            "with --hybrid: train the correction on sensor-frame measurements (a tracker or "
            "camera log) through --cell instead of poses (docs/measurements.md)")
        ->excludes(labeled);
    c->add_option("--model", o->model,
                  "model to continue from (calibration settings); omitted: a new network "
                  "(pretraining settings)")
        ->check(CLI::ExistingFile);
    c->add_option("--preset", o->preset, "thesis | thesis-as-reported | default")
        ->capture_default_str();
    c->add_option("--hybrid", o->hybrid,
                  "a new hybrid model correcting this robot's poses (TOML or URDF with --base and "
                  "--tip, e.g. from alcal identify; the preset's residual settings)")
        ->check(CLI::ExistingFile)
        ->excludes("--model");
    c->add_option("--epochs", o->epochs, "override the preset's epochs")
        ->check(CLI::Range(0, 1000000));
    c->add_option("--batch", o->batch, "override the preset's mini-batch size")
        ->check(CLI::Range(1, 1000000));
    c->add_option("--lr", o->lr, "override the preset's learning rate")->check(CLI::PositiveNumber);
    c->add_option("--validation", o->validation,
                  "labeled set for validation (reported per epoch; early stopping with --patience)")
        ->check(CLI::ExistingFile);
    c->add_option("--patience", o->patience,
                  "stop after this many epochs without validation improvement (0: off)")
        ->check(CLI::NonNegativeNumber);
    c->add_option("--threads", o->threads, "threads (the model does not depend on it)")
        ->check(CLI::Range(1, 256));
    c->add_option("--seed", o->seed, "random seed (initialization, shuffling, dropout)")
        ->required();
    c->add_option("--out", o->out, "output model file (.alm)")->required();
    out.push_back(
        {c, [=] {
           if (o->labeled.empty() && o->measured.measurements.empty())
             throw ConfigError("--labeled or --measurements is required");
           std::optional<RobotSource> hybrid_source;
           if (!o->hybrid.empty()) hybrid_source = load_robot_file(o->hybrid, o->robot);
           // The robot whose joints the data has: --robot, else the hybrid's own.
           const DhChain robot = o->robot.path.empty() && hybrid_source
                                     ? hybrid_source->chain
                                     : load_robot_or_default(o->robot);
           Dataset data;
           if (!o->measured.measurements.empty()) {
             if (!hybrid_source)
               throw ConfigError(
                   "--measurements trains a hybrid model: give --hybrid (the robot it corrects)");
             if (o->measured.cell.empty())
               throw ConfigError("--measurements needs --cell (e.g. from identify --cell-out)");
             data = flange_dataset(*hybrid_source, o->measured);
           } else {
             data = read_dataset(o->labeled, robot, {.require_labels = true});
           }
           std::optional<Model> start;
           if (!o->model.empty()) {
             start = load_model_option(o->model, o->robot, false);
             if (start->joints() != robot.dof())
               throw ConfigError("--model " + o->model + " takes " +
                                 std::to_string(start->joints()) + " joints, the robot has " +
                                 std::to_string(robot.dof()));
           }
           std::optional<DhChain> base;
           if (hybrid_source) {
             base = hybrid_source->chain;
             if (base->dof() != robot.dof())
               throw ConfigError("--hybrid " + o->hybrid + " has " + std::to_string(base->dof()) +
                                 " joints, the robot has " + std::to_string(robot.dof()));
           }
           Dataset v;
           if (!o->validation.empty())
             v = read_dataset(o->validation, robot, {.require_labels = true});
           ModelTrainingOptions options;
           options.preset = o->preset;
           options.seed = o->seed;
           if (o->epochs >= 0) options.epochs = o->epochs;
           if (o->batch > 0) options.batch_size = o->batch;
           if (o->lr > 0) options.learning_rate = o->lr;
           options.patience = o->patience;
           options.threads = o->threads;
           Progress bar("train");
           const auto on_epoch = [&](const EpochInfo& e) {
             bar.update(double(e.epoch) / e.epochs,
                        fmt::format("epoch {}/{} loss {:.4f}", e.epoch, e.epochs, e.train_loss));
           };
           const bool validated = v.size() > 0;
           const TrainedModel trained = train_model(
               data.Q, data.Y, options, start ? &*start : nullptr, base ? &*base : nullptr,
               validated ? &v.Q : nullptr, validated ? &v.Y : nullptr, on_epoch);
           bar.done();
           save_model(o->out, trained.model);
           const TrainReport& report = trained.report;
           fmt::print("trained {} epochs on {} samples (final training loss {:.5f}{}); wrote {}\n",
                      report.epochs_run, data.size(), report.final_train_loss,
                      report.stopped_early ? ", stopped early" : "", o->out);
           return 0;
         }});
  }
  {
    auto* c = app.add_subcommand("predict", "Predicted poses of the configurations in a CSV file");
    struct Opts {
      std::string model, in, out;
      RobotOption robot;
      bool clip = false;
      int threads = 1;
    };
    auto o = std::make_shared<Opts>();
    add_robot_option(c, o->robot, "robot description (for the joint limits)");
    c->add_option("--model", o->model, "model file (.alm)")->required()->check(CLI::ExistingFile);
    c->add_option("--in", o->in, "configurations CSV (q0..q6 in degrees)")
        ->required()
        ->check(CLI::ExistingFile);
    c->add_option("--out", o->out, "output CSV; stdout if omitted");
    c->add_flag("--clip", o->clip,
                "apply the thesis's clip (quaternion components > 1 set to 1) before normalizing");
    c->add_option("--threads", o->threads, "threads")->check(CLI::Range(1, 256));
    out.push_back({c, [=] {
                     const DhChain robot = load_robot_or_default(o->robot);
                     const Model model = load_model_option(o->model, o->robot, true);
                     Dataset d = read_dataset(o->in, robot);
                     d.Y = model.predict_poses(d.Q, o->threads, o->clip);
                     write_output(o->out, format_dataset(d));
                     return 0;
                   }});
  }
  {
    auto* c = app.add_subcommand(
        "eval",
        "Errors of a model, or of a robot description's kinematics, on a labeled test set or on "
        "sensor-frame measurements through a cell");
    struct Opts {
      std::string model, test, out, report;
      RobotOption robot;
      MeasurementOptions measured;
    };
    auto o = std::make_shared<Opts>();
    add_robot_option(c, o->robot,
                     "robot description: the joint limits, and without --model the kinematics "
                     "evaluated (e.g. from alcal identify)");
    c->add_option("--model", o->model,
                  "model file (.alm); omitted: the forward kinematics of --robot")
        ->check(CLI::ExistingFile);
    auto* test = c->add_option("--test", o->test, "labeled test set CSV")->check(CLI::ExistingFile);
    add_measurement_options(c, o->measured,
                            "with --measurements: the cell (e.g. from identify --cell-out)");
    test->excludes("--measurements");
    add_report_option(c, o->report);
    c->add_option("--out", o->out,
                  "with --measurements: per-target errors CSV "
                  "(target,n,mean_mm,rms_mm,p95_mm,max_mm,mean_deg,p95_deg,max_deg)");
    out.push_back(
        {c, [=] {
           if (!o->measured.measurements.empty())
             return eval_measurements(o->robot, o->measured, o->model, o->out, o->report);
           if (!o->report.empty()) throw ConfigError("--report needs --measurements");
           if (o->test.empty()) throw ConfigError("--test or --measurements is required");
           if (!o->out.empty()) throw ConfigError("--out needs --measurements");
           const DhChain robot = load_robot_or_default(o->robot);
           const Dataset d = read_dataset(o->test, robot, {.require_labels = true});
           const Eigen::MatrixXd predicted =
               o->model.empty() ? robot.forward_batch(d.Q)
                                : load_model_option(o->model, o->robot, true).predict_poses(d.Q);
           const PoseErrors e = pose_errors(predicted, d.Y);
           fmt::print("samples,position_mm,angular_rad,geodesic_deg\n{},{:.6f},{:.6f},{:.6f}\n",
                      d.size(), e.position_mm, e.angular_rad, e.geodesic_deg);
           return 0;
         }});
  }
}

}  // namespace alcal::cli
