// alcal select
#include <fmt/core.h>

#include <memory>
#include <optional>

#include "alcal/core/error.hpp"
#include "alcal/io/csv.hpp"
#include "alcal/io/robot_file.hpp"
#include "alcal/select/batch.hpp"
#include "alcal/select/query_selector.hpp"
#include "cli_common.hpp"

namespace alcal::cli {

void register_select_commands(CLI::App& app, std::vector<Command>& out) {
  auto* c = app.add_subcommand(
      "select", "Choose the next configurations to measure (pool or query-synthesis mode)");
  struct Opts {
    std::string method = "gsx", mode = "pool", pool, labeled, model, labels, robot, true_robot, out;
    std::string optimizer = "direct", order = "pick", features = "auto";
    double ridge = 1e-3;
    long bait_targets = 2000, sketch_dim = 512;
    bool exchange = false;
    long k = 0, evals = kQueryEvaluations, diverse_m = 0;
    double uncertainty_weight = 1.0, movement_penalty = 0;
    double seconds = 0;
    std::uint64_t seed = 1;
    int threads = 1;
    bool normalize = false, clamp = false;
    MeasurementNoise noise;
  };
  auto o = std::make_shared<Opts>();
  c->add_option("--method", o->method,
                "random | gsx | igs | mcd | mcd-diverse | maxdet | bait | lcmd")
      ->capture_default_str();
  c->add_option("--features", o->features,
                "maxdet, bait, lcmd: feature map, auto | jacobian (the pose Jacobian w.r.t. the "
                "identifiable DH parameters of --robot; auto) | grad (sketched parameter "
                "gradients of --model) | last (its last hidden layer) | combined (jacobian and "
                "grad of a hybrid --model)")
      ->capture_default_str();
  c->add_option("--sketch-dim", o->sketch_dim, "grad, combined: sketch dimension p")
      ->capture_default_str();
  c->add_option("--ridge", o->ridge,
                "maxdet, bait: prior precision, relative to one candidate's information")
      ->capture_default_str();
  c->add_flag("--exchange", o->exchange,
              "maxdet, bait: improve the greedy batch by exchanges (Fedorov) until none helps");
  c->add_option("--bait-targets", o->bait_targets,
                "bait: pool points whose mean predicted variance it reduces (0: all)")
      ->capture_default_str();
  c->add_option("--diverse-m", o->diverse_m,
                "mcd-diverse: candidates (the m most uncertain; default 5k)")
      ->check(CLI::NonNegativeNumber);
  c->add_option("--movement-penalty", o->movement_penalty,
                "cost-sensitive selection: utility - lambda * ||dq|| [per rad]")
      ->check(CLI::NonNegativeNumber);
  c->add_option("--uncertainty-weight", o->uncertainty_weight,
                "mcd-diverse: exponent w of the uncertainty in d * u^w")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  c->add_option("--mode", o->mode, "pool | query")->capture_default_str();
  c->add_option("--k", o->k, "batch size")->required()->check(CLI::Range(1L, 100000000L));
  c->add_option("--seed", o->seed, "random seed")->required();
  c->add_option("--pool", o->pool, "pool of candidate configurations (CSV, q0..q6); pool mode")
      ->check(CLI::ExistingFile);
  c->add_option("--labeled", o->labeled, "labeled set T measured so far (CSV); omitted: T is empty")
      ->check(CLI::ExistingFile);
  c->add_option("--model", o->model, "current model (.alm); needed by igs and mcd")
      ->check(CLI::ExistingFile);
  c->add_option("--labels", o->labels,
                "measured poses of every pool row (labeled CSV in pool order): iGS's labeler")
      ->check(CLI::ExistingFile);
  add_robot_option(c, o->robot,
                   "robot description (joint limits; the labeler unless --true-robot or --labels)");
  c->add_option("--true-robot", o->true_robot, "robot that labels iGS's picks in simulation")
      ->check(CLI::ExistingFile);
  c->add_option("--noise-pos", o->noise.position_mm, "simulated measurement noise on position [mm]")
      ->check(CLI::NonNegativeNumber);
  c->add_option("--noise-rot", o->noise.rotation_deg,
                "simulated measurement noise on orientation [deg]")
      ->check(CLI::NonNegativeNumber);
  c->add_flag(
      "--normalize", o->normalize,
      "distances on joints normalized by their range (default: raw radians, as the thesis)");
  c->add_option("--evals", o->evals, "query mode: DIRECT evaluations per pick (reproducible)")
      ->check(CLI::Range(1L, 100000000L));
  c->add_option("--seconds", o->seconds,
                "query mode: DIRECT wall time per pick instead of --evals (the thesis: 1 s)")
      ->check(CLI::PositiveNumber);
  c->add_option("--optimizer", o->optimizer,
                "direct | direct-l | nlopt-orig-direct | nlopt-orig-direct-l")
      ->capture_default_str();
  c->add_option("--threads", o->threads, "threads for the selectors")->check(CLI::Range(1, 256));
  c->add_option("--order", o->order,
                "row order of picks.csv: pick (selection order) | route (a short route from the "
                "last --labeled row)")
      ->capture_default_str();
  c->add_flag("--clamp", o->clamp,
              "clamp input angles outside the limits instead of rejecting them");
  c->add_option("--out", o->out,
                "picks CSV: index (pool mode), q0..q6 [deg], and for igs the labels obtained")
      ->required();
  out.push_back(
      {c, [=] {
         const Method method = method_from_string(o->method);
         DesignSettings design;
         try {
           design.features = feature_map_from_string(o->features);
         } catch (const ConfigError& e) {
           throw ConfigError(std::string("--features: ") + e.what());
         }
         if (design.features != FeatureMap::Auto && !is_design_method(method))
           throw ConfigError("--features " + o->features +
                             ": only --method maxdet, bait and lcmd use features");
         if (!(o->ridge > 0))
           throw ConfigError("--ridge " + std::to_string(o->ridge) + ": must be > 0");
         if (o->bait_targets < 0)
           throw ConfigError("--bait-targets " + std::to_string(o->bait_targets) +
                             ": must be >= 0");
         if (o->sketch_dim < 1)
           throw ConfigError("--sketch-dim " + std::to_string(o->sketch_dim) + ": must be >= 1");
         if (o->exchange && method != Method::MaxDet && method != Method::Bait)
           throw ConfigError("--exchange: only --method maxdet and bait have an exchange pass");
         design.ridge = o->ridge;
         design.bait_targets = o->bait_targets;
         design.sketch_dim = o->sketch_dim;
         design.exchange = o->exchange;
         if (o->noise.position_mm > 0) design.jacobian.position_sigma_mm = o->noise.position_mm;
         if (o->noise.rotation_deg > 0)
           design.jacobian.rotation_sigma_rad =
               o->noise.rotation_deg * 3.14159265358979323846 / 180;
         if (o->mode != "pool" && o->mode != "query")
           throw ConfigError("--mode: unknown value '" + o->mode + "' (valid: pool, query)");
         const bool pool_mode = o->mode == "pool";
         const DhChain robot = load_robot_or_default(o->robot);
         Dataset T;
         if (!o->labeled.empty())
           T = read_clampable_dataset(o->labeled, robot,
                                      {.require_labels = true, .clamp = o->clamp});
         std::optional<Model> model;
         if (!o->model.empty()) model = load_model(o->model);
         if (needs_model(method) && !model)
           throw ConfigError(o->method + " needs a model (--model)");
         const bool network_features = design.features == FeatureMap::Grad ||
                                       design.features == FeatureMap::Last ||
                                       design.features == FeatureMap::Combined;
         if (network_features && !model)
           throw ConfigError("--features " + o->features + " needs the network: --model");
         if (design.features == FeatureMap::Combined && !model->base)
           throw ConfigError("--features combined needs a hybrid --model (" + o->model +
                             " is a plain network)");
         if (model && model->joints() != robot.dof())
           throw ConfigError("--model " + o->model + " takes " + std::to_string(model->joints()) +
                             " joints, the robot has " + std::to_string(robot.dof()));
         Rng rng(o->seed);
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
               o->true_robot.empty() ? robot : load_robot_file(o->true_robot, {}).chain, o->noise,
               rng.fork(1).key());
         }
         // maxdet and bait linearize --robot: the current estimate (e.g. an identified robot).
         const SelectionInputs in{T.size() ? &T.Q : nullptr, T.size() ? &T.Y : nullptr,
                                  model ? &*model : nullptr, labeler.get(), &robot};
         Eigen::VectorXd scale;
         if (o->normalize) scale = (robot.upper() - robot.lower()).cwiseInverse();
         Selection s;
         if (pool_mode) {
           Pool pool(pool_data.Q);
           SelectorOptions so;
           so.method = method;
           so.input_scale = scale;
           so.threads = o->threads;
           so.diverse_candidates = o->diverse_m;
           so.uncertainty_weight = o->uncertainty_weight;
           so.movement_penalty = o->movement_penalty;
           so.design = design;
           s = select_from_pool(so, pool, in, o->k, rng);
         } else {
           QueryOptions qo;
           qo.method = method;
           qo.input_scale = scale;
           qo.movement_penalty = o->movement_penalty;
           qo.design = design;
           qo.minimizer = minimizer_by_name(o->optimizer, qo.direct.mode);
           if (o->seconds > 0) {
             qo.direct.max_evaluations = 0;
             qo.direct.max_seconds = o->seconds;
           } else {
             qo.direct.max_evaluations = o->evals;
           }
           s = synthesize_queries(qo, robot.lower(), robot.upper(), in, o->k, rng);
         }
         if (o->order != "pick" && o->order != "route")
           throw ConfigError("--order: unknown value '" + o->order + "' (valid: pick, route)");
         if (o->order == "route") {
           const Eigen::VectorXd last =
               T.size() ? Eigen::VectorXd(T.Q.col(T.size() - 1)) : Eigen::VectorXd();
           s = along_short_route(std::move(s), T.size() ? &last : nullptr);
         }
         const double kDeg = 180.0 / 3.14159265358979323846;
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
           values.block(r, c, robot.dof(), 1) = s.Q.col(c) * kDeg;
           if (with_labels) values.block(r + robot.dof(), c, 7, 1) = s.Y.col(c);
         }
         write_output(o->out, format_csv(header, values));
         return 0;
       }});
}

}  // namespace alcal::cli
