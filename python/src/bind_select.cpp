// alcal.select (pool mode) and alcal.query (query synthesis), as `alcal select`.
#include <memory>
#include <optional>

#include "alcal/calib/calibration.hpp"
#include "alcal/core/error.hpp"
#include "alcal/io/robot_file.hpp"
#include "alcal/select/method_registry.hpp"
#include "alcal/select/query_selector.hpp"
#include "alcal/select/route.hpp"
#include "bindings.hpp"
#include "convert.hpp"
#ifdef ALCAL_HAVE_NLOPT
#endif

namespace alcal::python {

using namespace pybind11::literals;

namespace {

// What both modes share: the robot, the measured set T, the model and the labeler.
struct Request {
  std::optional<DhChain> robot_storage;
  const DhChain* robot = nullptr;
  Columns TQ, TY;
  const Model* model = nullptr;
  std::unique_ptr<Labeler> labeler;
  SelectionInputs inputs() const {
    const bool have = TQ.values.cols() > 0;
    // maxdet and bait linearize the robot: the current estimate (e.g. an identified robot).
    return {have ? &TQ.values : nullptr, have ? &TY.values : nullptr, model, labeler.get(), robot};
  }
};

// The engine's check, said with the keyword (the engine names SelectionInputs::model).
void check_model(Method method, const Model* model) {
  if (needs_model(method) && !model)
    throw py::value_error(to_string(method) + " needs a model (model=)");
}

void prepare(Request& r, const std::optional<DhChain>& robot, py::object measured,
             const Model* model, bool clamp, int threads) {
  if (threads < 1 || threads > 256)
    throw py::value_error("threads: must be in [1, 256], got " + std::to_string(threads));
  if (robot)
    r.robot = &*robot;
  else
    r.robot = &r.robot_storage.emplace(default_robot());
  if (!measured.is_none()) {
    const auto pair = setting_cast<py::tuple>(measured, "measured", "a (q, poses) tuple");
    if (pair.size() != 2) throw py::value_error("measured: expected a (q, poses) tuple");
    r.TQ = read_angles(pair[0], *r.robot, "measured q", clamp);
    r.TY = read_poses(pair[1], "measured poses");
    if (r.TQ.values.cols() != r.TY.values.cols())
      throw py::value_error("measured: q has " + std::to_string(r.TQ.values.cols()) +
                            " rows but poses has " + std::to_string(r.TY.values.cols()));
  }
  r.model = model;
  if (model && model->joints() != r.robot->dof())
    throw py::value_error("model takes " + std::to_string(model->joints()) +
                          " joints, the robot has " + std::to_string(r.robot->dof()));
}

void simulated_labeler(Request& r, const std::optional<TrueRobot>& true_robot, double noise_pos,
                       double noise_rot, const Rng& rng) {
  const MeasurementNoise noise{noise_pos, noise_rot};
  validate(noise);
  r.labeler = std::make_unique<SimulatedLabeler>(true_robot ? *true_robot : TrueRobot(*r.robot),
                                                 noise, rng.fork(1).key());
}

// The row order of the picks: pick order, or a short route from the last measured configuration.
std::vector<Eigen::Index> visiting_order(const std::string& order, const Selection& s,
                                         const Request& r) {
  if (order != "pick" && order != "route")
    throw ConfigError("order: unknown value '" + order + "' (valid: pick, route)");
  const Eigen::Index n = r.TQ.values.cols();
  const Eigen::VectorXd last = n ? Eigen::VectorXd(r.TQ.values.col(n - 1)) : Eigen::VectorXd();
  std::vector<Eigen::Index> out =
      order == "route" ? short_route(s.Q, n ? &last : nullptr) : std::vector<Eigen::Index>{};
  if (out.empty())
    for (Eigen::Index c = 0; c < s.Q.cols(); ++c) out.push_back(c);
  return out;
}

// The selection settings both modes share, as `alcal select` takes them; checked by the
// engine, its errors naming the keywords.
CalibrationConfig selection_config(const std::string& method, SelectionMode mode,
                                   const std::string& features, double ridge,
                                   long long bait_targets, long long sketch_dim, bool exchange,
                                   double noise_pos, double noise_rot, bool normalize,
                                   double movement_penalty) {
  CalibrationConfig c;
  SelectionSettings& s = c.selection;
  s.method = method_from_string(method);  // new engine methods pass straight through
  s.mode = mode;
  try {
    s.design.features = feature_map_from_string(features);
  } catch (const ConfigError& e) {
    throw ConfigError(std::string("features: ") + e.what());
  }
  s.design.ridge = ridge;
  s.design.bait_targets = bait_targets;
  s.design.sketch_dim = sketch_dim;
  s.design.exchange = exchange;
  s.normalize_inputs = normalize;
  s.movement_penalty = movement_penalty;
  c.noise = {noise_pos, noise_rot};
  return c;
}

void check_selection(const CalibrationConfig& c) {
  validate_naming_keywords([&] { validate_selection(c); });
}

void check_k(long long k) {
  if (k < 1)
    throw py::value_error("k: the batch size must be at least 1, got " + std::to_string(k));
}

py::array_t<std::int64_t> select(const std::string& method_name, py::object pool_array, long long k,
                                 py::object measured, const Model* model, std::uint64_t seed,
                                 const std::optional<DhChain>& robot, py::object labels,
                                 const std::optional<TrueRobot>& true_robot, double noise_pos,
                                 double noise_rot, bool normalize, long long diverse_m,
                                 double uncertainty_weight, double movement_penalty, int threads,
                                 bool clamp, const std::string& order, const std::string& features,
                                 double ridge, long long bait_targets, long long sketch_dim,
                                 bool exchange) {
  CalibrationConfig c =
      selection_config(method_name, SelectionMode::Pool, features, ridge, bait_targets, sketch_dim,
                       exchange, noise_pos, noise_rot, normalize, movement_penalty);
  c.selection.diverse_candidates = diverse_m;
  c.selection.uncertainty_weight = uncertainty_weight;
  c.threads = threads;
  check_selection(c);
  const Method method = c.selection.method;
  check_k(k);
  Request r;
  prepare(r, robot, measured, model, clamp, threads);
  Columns pool = read_angles(pool_array, *r.robot, "pool", clamp);
  Rng rng(seed);
  if (!labels.is_none()) {
    Columns L = read_poses(labels, "labels");
    if (L.values.cols() != pool.values.cols())
      throw py::value_error("labels: " + std::to_string(L.values.cols()) + " poses for a pool of " +
                            std::to_string(pool.values.cols()) +
                            " configurations (one per pool row)");
    if (true_robot) throw py::value_error("labels and true_robot both label the picks: give one");
    r.labeler = std::make_unique<TableLabeler>(std::move(L.values));
  } else {
    simulated_labeler(r, true_robot, noise_pos, noise_rot, rng);
  }
  check_model(method, model);
  Selection s;
  {
    py::gil_scoped_release nogil;
    std::optional<Pool> p(std::move(pool.values));
    s = select_batch(c, *r.robot, p, r.inputs(), method, k, rng);
  }
  std::vector<Eigen::Index> picks;
  for (Eigen::Index c : visiting_order(order, s, r)) picks.push_back(s.indices[std::size_t(c)]);
  return to_indices(picks);
}

py::array query(const std::string& method_name, long long k, py::object measured,
                const Model* model, std::uint64_t seed, const std::optional<DhChain>& robot,
                const std::optional<TrueRobot>& true_robot, double noise_pos, double noise_rot,
                bool normalize, double movement_penalty, long long evals, double seconds,
                const std::string& optimizer, bool clamp, const std::string& order,
                const std::string& features, double ridge, long long bait_targets,
                long long sketch_dim, bool exchange) {
  CalibrationConfig c =
      selection_config(method_name, SelectionMode::Query, features, ridge, bait_targets, sketch_dim,
                       exchange, noise_pos, noise_rot, normalize, movement_penalty);
  QueryBudget& q = c.selection.query;
  q.evaluations = evals;
  q.seconds = seconds;
  q.minimizer = minimizer_by_name(optimizer, q.direct_mode);
  check_selection(c);
  const Method method = c.selection.method;
  check_k(k);
  Request r;
  prepare(r, robot, measured, model, clamp, 1);
  Rng rng(seed);
  simulated_labeler(r, true_robot, noise_pos, noise_rot, rng);
  check_model(method, model);
  Selection s;
  {
    py::gil_scoped_release nogil;
    std::optional<Pool> no_pool;
    s = select_batch(c, *r.robot, no_pool, r.inputs(), method, k, rng);
  }
  const std::vector<Eigen::Index> rows = visiting_order(order, s, r);
  const double kDegPerRad = 180.0 / 3.14159265358979323846;  // as `alcal select` writes picks
  Eigen::MatrixXd Q(s.Q.rows(), s.Q.cols());
  for (Eigen::Index c = 0; c < s.Q.cols(); ++c)
    Q.col(c) = s.Q.col(rows[std::size_t(c)]) * kDegPerRad;
  return to_rows(std::move(Q));
}

}  // namespace

void bind_select(py::module_& m) {
  m.def(
      "selection_methods",
      [] {
        py::list out;
        for (const MethodInfo& i : selection_methods()) {
          py::dict d;
          d["name"] = i.name;
          d["needs_network"] = i.needs_network;
          d["design"] = i.design;
          d["exchange"] = i.exchange;
          d["query"] = i.query;
          d["help"] = i.help;
          out.append(d);
        }
        return out;
      },
      R"(The selection methods, as the engine's registry lists them: one dict per method
(name, needs_network, design, exchange, query, help), in the help's order.)");
  m.def(
      "select", &select, "method"_a, "pool"_a, "k"_a, py::kw_only(), "measured"_a = py::none(),
      "model"_a = py::none(), "seed"_a = 1, "robot"_a = py::none(), "labels"_a = py::none(),
      "true_robot"_a = py::none(), "noise_pos"_a = 0.0, "noise_rot"_a = 0.0, "normalize"_a = false,
      "diverse_m"_a = 0, "uncertainty_weight"_a = 1.0, "movement_penalty"_a = 0.0, "threads"_a = 1,
      "clamp"_a = false, "order"_a = "pick", "features"_a = "auto", "ridge"_a = kDesignRidge,
      "bait_targets"_a = kBaitTargets, "sketch_dim"_a = kSketchDim, "exchange"_a = false,
      R"(Pool-based active learning: the k pool rows to measure next (as `alcal select --mode pool`).

method: a selector name of the engine: 'random', 'gsx' (greedy sampling on the inputs),
  'igs' (improved greedy sampling: inputs and outputs), 'mcd' (Monte-Carlo dropout),
  'mcd-diverse' (a non-redundant McD batch), 'maxdet' (D-optimal), 'bait' (I-optimal),
  'lcmd', 'auto' (model-robust: maxdet while the measured poses fit `robot` to the noise,
  else kernel herding); alcal.selection_methods() lists them all.
pool: candidate configurations [deg], shape (N, dof).
k: batch size (at most N).
measured: the labeled set T measured so far, a (q (n, dof) [deg], poses (n, 7)) tuple.
model: the current Model (igs, mcd, mcd-diverse need one).
seed: the selector's random stream (the CLI's --seed).
robot: joint limits and dof (default: the embedded iCub arm).
labels: measured poses (N, 7) of every pool row: iGS's labeler. Otherwise iGS labels its
  picks by simulation with true_robot (default: robot) and noise_pos [mm] / noise_rot [deg].
normalize: distances on joints scaled by their range (default: raw radians, the thesis).
diverse_m, uncertainty_weight: mcd-diverse's candidates m (0: 5k) and exponent w.
movement_penalty: cost-sensitive selection, utility - lambda * ||dq|| [per rad].
threads: the picks do not depend on it.
order: 'pick' (selection order) or 'route' (a short route from the last measured row).
features, ridge, bait_targets, sketch_dim, exchange: the design selectors' (maxdet, bait,
  lcmd) feature map ('auto', 'jacobian': the pose Jacobian of `robot`, the current
  estimate; 'grad', 'last', 'combined': of `model`), prior precision, BAIT's target points,
  the gradient sketch's dimension, and the exchange pass (maxdet, bait).
Returns the picked pool row indices, shape (k,), int64 - the CLI's index column.)");

  m.def("query", &query, "method"_a, "k"_a, py::kw_only(), "measured"_a = py::none(),
        "model"_a = py::none(), "seed"_a = 1, "robot"_a = py::none(), "true_robot"_a = py::none(),
        "noise_pos"_a = 0.0, "noise_rot"_a = 0.0, "normalize"_a = false, "movement_penalty"_a = 0.0,
        "evals"_a = kQueryEvaluations, "seconds"_a = 0.0, "optimizer"_a = "direct",
        "clamp"_a = false, "order"_a = "pick", "features"_a = "auto", "ridge"_a = kDesignRidge,
        "bait_targets"_a = kBaitTargets, "sketch_dim"_a = kSketchDim, "exchange"_a = false,
        R"(Query-synthesis active learning: k new configurations [deg], shape (k, dof), each
maximizing the selector's utility over the whole joint box with DIRECT
(as `alcal select --mode query`).

method, measured, model, seed, robot, true_robot, noise_pos, noise_rot, normalize,
movement_penalty, order, features, ridge, bait_targets, sketch_dim, exchange: as for select.
evals: DIRECT evaluations per pick (reproducible); seconds > 0: a time budget instead.
optimizer: 'direct', 'direct-l', 'nlopt-orig-direct' or 'nlopt-orig-direct-l'.)");
}

}  // namespace alcal::python
