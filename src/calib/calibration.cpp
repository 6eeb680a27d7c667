#include "alcal/calib/calibration.hpp"

#include <chrono>
#include <cmath>
#include <map>
#include <optional>

#include "alcal/core/error.hpp"
#include "alcal/kinematics/sampling.hpp"
#include "alcal/model/model.hpp"
#include "alcal/nn/mc_dropout.hpp"
#include "alcal/select/route.hpp"

namespace alcal {

ModelKind model_kind_from_string(const std::string& name) {
  if (name == "mlp") return ModelKind::Mlp;
  if (name == "hybrid") return ModelKind::Hybrid;
  if (name == "dh") return ModelKind::Dh;
  throw ConfigError("unknown model kind '" + name + "' (valid: mlp, hybrid, dh)");
}

std::string to_string(ModelKind k) {
  switch (k) {
    case ModelKind::Mlp: return "mlp";
    case ModelKind::Hybrid: return "hybrid";
    case ModelKind::Dh: return "dh";
  }
  return "?";
}

int iteration_count(const CalibrationConfig& c) {
  return c.pose_counts.empty() ? c.iterations : int(c.pose_counts.size());
}

Eigen::Index batch_size(const CalibrationConfig& c, int it) {
  if (c.pose_counts.empty()) return c.batch;
  const auto i = std::size_t(it - 1);
  return c.pose_counts[i] - (i ? c.pose_counts[i - 1] : 0);
}

void validate(const CalibrationConfig& c) {
  auto fail = [](const std::string& field, const std::string& value, const std::string& why) {
    throw ConfigError(field + " = " + value + "; " + why);
  };
  for (std::size_t i = 0; i < c.pose_counts.size(); ++i)
    if (c.pose_counts[i] < 1 || (i && c.pose_counts[i] <= c.pose_counts[i - 1]))
      fail("pose_counts", std::to_string(c.pose_counts[i]), "the counts must be >= 1 and strictly increasing");
  if (c.pose_counts.empty()) {
    if (c.batch < 1) fail("batch", std::to_string(c.batch), "must be >= 1");
    if (c.iterations < 1) fail("iterations", std::to_string(c.iterations), "must be >= 1");
  }
  if (c.model_kind == ModelKind::Dh && c.method != Method::Random && c.method != Method::Gsx && !is_design_method(c.method))
    fail("method", to_string(c.method),
         "model kind dh has no network to predict with or drop out of: use random, gsx, maxdet or bait");
  if (!is_design_method(c.method) && c.design.features != FeatureMap::Auto)
    fail("design.features", to_string(c.design.features), "only maxdet and bait use features");
  if (c.model_kind == ModelKind::Mlp && is_design_method(c.method)) {
    if (c.design.features == FeatureMap::Jacobian)
      fail("design.features", "jacobian", "model kind mlp has no DH model to linearize: use model kind dh or hybrid");
    fail("method", to_string(c.method),
         "its features (auto: jacobian) need a DH model, and model kind mlp has none: use model kind dh or hybrid");
  }
  if (c.model_kind == ModelKind::Hybrid && c.hybrid_on_nominal && is_design_method(c.method))
    fail("method", to_string(c.method), "hybrid on the nominal base identifies no DH parameters to design for");
  if (is_design_method(c.method)) {
    try {
      validate(c.design);
    } catch (const ConfigError& e) {
      const std::string msg = e.what();
      throw ConfigError("design." + msg.substr(msg.find("::") + 2));
    }
  }
  if (c.model_kind == ModelKind::Dh && c.stopping.uncertainty_below > 0)
    fail("uncertainty_below", std::to_string(c.stopping.uncertainty_below), "model kind dh has no MC-dropout uncertainty");
  if (c.preset.calibrate_min_steps < 0)
    fail("preset.calibrate_min_steps", std::to_string(c.preset.calibrate_min_steps), "must be >= 0");
  if (!(c.preset.replay_ratio >= 0)) fail("preset.replay_ratio", std::to_string(c.preset.replay_ratio), "must be >= 0");
  if (c.preset.residual_holdout < 0 || c.preset.residual_holdout == 1)
    fail("preset.residual_holdout", std::to_string(c.preset.residual_holdout), "must be 0 (off) or >= 2");
  if (c.preset.residual_steps < 1) fail("preset.residual_steps", std::to_string(c.preset.residual_steps), "must be >= 1");
  if (c.repetitions < 1) fail("repetitions", std::to_string(c.repetitions), "must be >= 1");
  if (c.test_size < 1) fail("test_size", std::to_string(c.test_size), "must be >= 1");
  if (!c.query_mode) {
    if (c.pool_size < 1) fail("pool_size", std::to_string(c.pool_size), "must be >= 1");
    if (!c.pose_counts.empty() && c.pose_counts.back() > c.pool_size)
      fail("pose_counts", std::to_string(c.pose_counts.back()),
           "more poses than the pool holds (" + std::to_string(c.pool_size) + ")");
    if (c.pose_counts.empty() && c.batch * c.iterations > c.pool_size)
      fail("batch", std::to_string(c.batch),
           "batch x iterations (" + std::to_string(c.batch * c.iterations) + ") is larger than the pool (" +
               std::to_string(c.pool_size) + ")");
  }
  if (c.query_mode && c.query_evaluations < 1 && !(c.query_seconds > 0))
    fail("query_evaluations", std::to_string(c.query_evaluations), "must be >= 1 (or set query_seconds)");
  if (c.threads < 1) fail("threads", std::to_string(c.threads), "must be >= 1");
  if (c.preset.pretrain_samples < 1) fail("preset.pretrain_samples", std::to_string(c.preset.pretrain_samples), "must be >= 1");
  if (c.preset.standardizer_samples < 2)
    fail("preset.standardizer_samples", std::to_string(c.preset.standardizer_samples), "must be >= 2");
  validate(c.preset.network);
  validate(c.preset.pretrain);
  validate(c.preset.calibrate);
  validate(c.preset.residual);
  validate(c.noise);
  validate(c.stopping);
}

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Independent streams of one repetition, so that e.g. the test set does not depend on
// the selector's draws.
enum Stream : std::uint64_t { kStandardizer = 1, kPretrain, kTest, kPool, kInit, kTrain, kSelect, kNoise };

}  // namespace

std::vector<IterationRecord> run_calibration(const CalibrationConfig& c, const DhChain& nominal, const TrueRobot& truth,
                                             const CalibrationCallback& progress) {
  validate(c);
  if (nominal.dof() != truth.chain().dof())
    throw ConfigError("the true robot has " + std::to_string(truth.chain().dof()) + " joints, the nominal robot " +
                      std::to_string(nominal.dof()));
  if (c.preset.network.sizes.front() != nominal.dof() || c.preset.network.sizes.back() != 7)
    throw ConfigError("preset network sizes do not match the robot: input must be " + std::to_string(nominal.dof()) +
                      " and output 7");
  std::vector<IterationRecord> out;
  TrainOptions pretrain = c.preset.pretrain, calibrate = c.preset.calibrate;
  pretrain.threads = calibrate.threads = c.threads;
  for (int rep = 0; rep < c.repetitions; ++rep) {
    const Rng root(c.seed + std::uint64_t(rep));
    auto stream = [&](Stream s) { return root.fork(s); };
    auto report = [&](int it, int epoch, int epochs, const char* stage) {
      if (progress) progress({rep, c.repetitions, it, iteration_count(c), epoch, epochs, stage});
    };

    // Standardizers from random labeled samples of the nominal robot (thesis §4.2.2).
    Rng rs = stream(kStandardizer);
    const Eigen::MatrixXd Qs = sample_configurations(nominal, c.preset.standardizer_samples, rs);
    Rng ri = stream(kInit);
    Model model{Mlp<float>(c.preset.network, ri), Standardizer::fit(Qs), Standardizer::fit(nominal.forward_batch(Qs))};
    const bool plain = c.model_kind == ModelKind::Mlp, hybrid = c.model_kind == ModelKind::Hybrid;
    const bool identify = c.model_kind == ModelKind::Dh || (hybrid && !c.hybrid_on_nominal);
    DhChain identified = nominal;  // dh: the model; hybrid: the base the network corrects
    bool corrections_scaled = false;
    if (hybrid) model = hybrid_model(c.preset.network, Qs, nominal, ri);

    // Pretraining on the nominal robot (thesis §4.2.3).
    Rng rp = stream(kPretrain);
    const Eigen::MatrixXd Qp = sample_configurations(nominal, c.preset.pretrain_samples, rp);
    const Eigen::MatrixXd Yp = nominal.forward_batch(Qp, c.threads);
    Rng rt = stream(kTrain);
    const auto t_pretrain = std::chrono::steady_clock::now();
    if (plain) {  // hybrid and dh start from the kinematic model itself
      Adam<float> adam(model.net.num_params(), c.preset.adam);
      train(model.net, adam, model.standardize_inputs(Qp), model.standardize_outputs(Yp),
            pretrain, rt, [&](const EpochInfo& e) { report(0, e.epoch, e.epochs, "pretrain"); });
    }

    // The fixed test set: noise-free poses of the true robot (the error to the real hand).
    Rng rtest = stream(kTest);
    const Eigen::MatrixXd Qtest = sample_configurations(nominal, c.test_size, rtest);
    const Eigen::MatrixXd Ytest = truth.poses(Qtest, c.threads);
    auto predict = [&](const Eigen::MatrixXd& Q) {
      return c.model_kind == ModelKind::Dh ? identified.forward_batch(Q, c.threads) : model.predict_poses(Q, c.threads);
    };
    auto evaluate = [&](IterationRecord& rec) {
      const auto t0 = std::chrono::steady_clock::now();
      rec.errors = pose_errors(predict(Qtest), Ytest);
      rec.seconds_eval = seconds_since(t0);
    };
    IterationRecord pre;
    pre.repetition = rep;
    pre.seconds_train = seconds_since(t_pretrain);
    evaluate(pre);
    out.push_back(pre);

    Rng rpool = stream(kPool);
    std::optional<Pool> pool;
    if (!c.query_mode) pool.emplace(sample_configurations(nominal, c.pool_size, rpool));
    SimulatedLabeler labeler(truth, c.noise, stream(kNoise).key());
    Rng rsel = stream(kSelect);
    Eigen::MatrixXd TQ(nominal.dof(), 0), TY(7, 0);
    Eigen::MatrixXd VQ(nominal.dof(), 0), VY(7, 0);  // held-out measured poses (validation rules)
    std::vector<double> validation_history;
    long measured = 0;
    Adam<float> adam(model.net.num_params(), c.preset.adam);
    Eigen::VectorXd scale;
    if (c.normalize_inputs) scale = (nominal.upper() - nominal.lower()).cwiseInverse();

    const int iterations = iteration_count(c);
    for (int it = 1; it <= iterations; ++it) {
      const Eigen::Index wanted = batch_size(c, it);
      const Eigen::Index batch =
          c.stopping.max_poses > 0 ? std::min<Eigen::Index>(wanted, c.stopping.max_poses - measured) : wanted;
      IterationRecord rec;
      rec.repetition = rep;
      rec.iteration = it;
      report(it, 0, 0, "select");
      auto t0 = std::chrono::steady_clock::now();
      const SelectionInputs in{TQ.cols() ? &TQ : nullptr, TY.cols() ? &TY : nullptr,
                               c.model_kind == ModelKind::Dh ? nullptr : &model, &labeler, identify ? &identified : nullptr};
      Selection s;
      // The settings pool and query selectors share.
      // A new hybrid network is the zero correction, without MC-dropout uncertainty:
      // McD's first batch is random.
      const bool no_uncertainty = hybrid && TQ.cols() == 0;
      auto common = [&](auto& opts) {
        opts.method = no_uncertainty && (c.method == Method::Mcd || c.method == Method::McdDiverse) ? Method::Random : c.method;
        opts.input_scale = scale;
        opts.mc_passes = c.preset.mc_passes;
        opts.movement_penalty = c.movement_penalty;
        opts.design = c.design;
        if (c.noise.position_mm > 0) opts.design.jacobian.position_sigma_mm = c.noise.position_mm;
        if (c.noise.rotation_deg > 0) opts.design.jacobian.rotation_sigma_rad = c.noise.rotation_deg * 3.14159265358979323846 / 180;
      };
      if (pool) {
        SelectorOptions so;
        common(so);
        so.threads = c.threads;
        so.diverse_candidates = c.diverse_candidates;
        so.uncertainty_weight = c.uncertainty_weight;
        s = select_from_pool(so, *pool, in, batch, rsel);
      } else {
        QueryOptions qo;
        common(qo);
        qo.minimizer = c.minimizer;
        qo.direct.mode = c.direct_mode;
        qo.direct.max_evaluations = c.query_seconds > 0 ? 0 : c.query_evaluations;
        qo.direct.max_seconds = c.query_seconds;
        s = synthesize_queries(qo, nominal.lower(), nominal.upper(), in, batch, rsel);
      }
      // The measurement order: pick order, or a short route from the last measured pose.
      const Eigen::VectorXd last = TQ.cols() ? Eigen::VectorXd(TQ.col(TQ.cols() - 1)) : Eigen::VectorXd();
      const Eigen::VectorXd* from = TQ.cols() ? &last : nullptr;
      if (c.route_batches) {
        const auto order = short_route(s.Q, from);
        Selection r = s;
        for (std::size_t j = 0; j < order.size(); ++j) {
          r.indices[j] = s.indices[std::size_t(order[j])];
          r.Q.col(Eigen::Index(j)) = s.Q.col(order[j]);
          if (s.Y.cols() == s.Q.cols()) r.Y.col(Eigen::Index(j)) = s.Y.col(order[j]);
        }
        s = std::move(r);
      }
      rec.travel_deg = joint_travel(s.Q, {}, from) * 180.0 / 3.14159265358979323846;
      rec.seconds_select = seconds_since(t0);

      // iGS labeled its picks while selecting (each label enters the next distance).
      report(it, 0, 0, "label");
      t0 = std::chrono::steady_clock::now();
      if (s.Y.cols() != s.Q.cols()) {
        s.Y.resize(7, s.Q.cols());
        for (Eigen::Index j = 0; j < s.Q.cols(); ++j) s.Y.col(j) = labeler.label(s.indices[std::size_t(j)], s.Q.col(j).data());
      }
      rec.seconds_label = seconds_since(t0);
      // Every validation_every-th measured pose is held out when a validation rule is on.
      for (Eigen::Index j = 0; j < s.Q.cols(); ++j) {
        const bool held_out = c.stopping.needs_validation() && (measured + 1) % c.stopping.validation_every == 0;
        Eigen::MatrixXd& Q = held_out ? VQ : TQ;
        Eigen::MatrixXd& Y = held_out ? VY : TY;
        Q.conservativeResize(Eigen::NoChange, Q.cols() + 1);
        Q.col(Q.cols() - 1) = s.Q.col(j);
        Y.conservativeResize(Eigen::NoChange, Y.cols() + 1);
        Y.col(Y.cols() - 1) = s.Y.col(j);
        ++measured;
      }
      rec.n_train = TQ.cols();

      // Train on the whole training set (thesis §4.5).
      t0 = std::chrono::steady_clock::now();
      auto on_epoch = [&](const EpochInfo& e) { report(it, e.epoch, e.epochs, "train"); };
      if (identify) identified = identify_dh(nominal, TQ, TY, c.identification).chain;
      if (hybrid) {
        if (identify) model.base = identified;
        if (!corrections_scaled) {  // the first measurements set the scale of the corrections
          model.output = correction_standardizer(model.network_targets(TQ, TY));
          corrections_scaled = true;
        }
        TrainOptions residual = c.preset.residual;
        residual.threads = c.threads;
        residual.epochs = epochs_for_steps(c.preset.residual_steps, long(TQ.cols()), residual.batch_size);
        // A new correction network each batch (the scale of the corrections kept): better
        // than continuing from the last one (docs/model-kinds.md).
        Rng fresh = stream(kInit).fork(std::uint64_t(it));
        const Standardizer scale = model.output;
        model = hybrid_model(c.preset.network, Qs, *model.base, fresh);
        model.output = scale;
        Adam<float> adam_h(model.net.num_params(), c.preset.adam);
        const int k = c.preset.residual_holdout;
        if (k > 0 && TQ.cols() >= 2 * k) {
          std::vector<Eigen::Index> fit, check;
          for (Eigen::Index j = 0; j < TQ.cols(); ++j) (j % k == k - 1 ? check : fit).push_back(j);
          const Eigen::MatrixXd FQ = TQ(Eigen::all, fit), FY = TY(Eigen::all, fit);
          const Eigen::MatrixXd CQ = TQ(Eigen::all, check), CY = TY(Eigen::all, check);
          const Eigen::MatrixXf XC = model.standardize_inputs(CQ), YC = model.standardize_labels(CQ, CY);
          residual.patience = residual.epochs;  // keep the best epoch, never stop early
          train(model.net, adam_h, model.standardize_inputs(FQ), model.standardize_labels(FQ, FY), residual, rt, on_epoch,
                &XC, &YC);
        } else {
          train(model.net, adam_h, model.standardize_inputs(TQ), model.standardize_labels(TQ, TY), residual, rt, on_epoch);
        }
      } else if (plain) {
        if (c.preset.reset_optimizer_each_iteration) adam.reset();
        const Eigen::Index replay = std::min<Eigen::Index>(Qp.cols(), Eigen::Index(c.preset.replay_ratio * double(TQ.cols())));
        Eigen::MatrixXd XQ(TQ.rows(), TQ.cols() + replay), XY(7, TQ.cols() + replay);
        XQ << TQ, Qp.leftCols(replay);
        XY << TY, Yp.leftCols(replay);
        TrainOptions plain_options = calibrate;
        plain_options.epochs =
            std::max(calibrate.epochs, epochs_for_steps(c.preset.calibrate_min_steps, long(XQ.cols()), calibrate.batch_size));
        train(model.net, adam, model.standardize_inputs(XQ), model.standardize_outputs(XY), plain_options, rt, on_epoch);
      }
      rec.seconds_train = seconds_since(t0);
      report(it, 0, 0, "eval");
      evaluate(rec);
      if (c.model_kind == ModelKind::Dh) {
        JacobianFeatureOptions jo;
        if (c.noise.position_mm > 0) jo.position_sigma_mm = c.noise.position_mm;
        if (c.noise.rotation_deg > 0) jo.rotation_sigma_rad = c.noise.rotation_deg * 3.14159265358979323846 / 180;
        const Eigen::MatrixXd basis = Qtest.leftCols(std::min<Eigen::Index>(500, Qtest.cols()));
        const LinearizedError p = predicted_position_error(JacobianFeatures(identified, basis, jo), TQ, Qtest, c.threads);
        rec.predicted_mm = p.mean_position_mm;
        rec.predicted_rms_mm = p.rms_position_mm;
      }
      if (VQ.cols() > 0) {
        rec.validation_mm = pose_errors(predict(VQ), VY).position_mm;
        validation_history.push_back(rec.validation_mm);
      }
      if (c.stopping.uncertainty_below > 0) {
        const Eigen::MatrixXd& U = pool ? pool->candidates() : Qtest;  // query mode: the test configurations
        McDropoutOptions mo{c.preset.mc_passes, counter_hash(c.seed, std::uint64_t(rep), std::uint64_t(it), 7), c.threads};
        rec.uncertainty = double(mc_dropout_uncertainty(model.net, model.standardize_inputs(U), mo).mean());
      }
      rec.stopped_by = stopping_rule(c.stopping, measured, validation_history, rec.uncertainty);
      out.push_back(rec);
      if (!rec.stopped_by.empty()) break;
    }
  }
  return out;
}

std::vector<IterationSummary> summarize(const std::vector<IterationRecord>& records) {
  std::map<int, std::vector<const IterationRecord*>> by_iteration;
  for (const auto& r : records) by_iteration[r.iteration].push_back(&r);
  std::vector<IterationSummary> out;
  for (const auto& entry : by_iteration) {
    const auto& rs = entry.second;  // a plain reference: clang 14 cannot capture bindings
    IterationSummary s;
    s.iteration = entry.first;
    s.n_train = rs.front()->n_train;
    s.repetitions = int(rs.size());
    const double n = double(rs.size());
    auto stat = [&](auto get, double& mean, double& sem) {
      double m = 0;
      for (auto* r : rs) m += get(*r);
      m /= n;
      double ss = 0;
      for (auto* r : rs) ss += (get(*r) - m) * (get(*r) - m);
      mean = m;
      sem = rs.size() > 1 ? std::sqrt(ss / (n - 1) / n) : 0.0;
    };
    stat([](const IterationRecord& r) { return r.errors.position_mm; }, s.mean.position_mm, s.sem.position_mm);
    stat([](const IterationRecord& r) { return r.errors.angular_rad; }, s.mean.angular_rad, s.sem.angular_rad);
    stat([](const IterationRecord& r) { return r.errors.geodesic_deg; }, s.mean.geodesic_deg, s.sem.geodesic_deg);
    double unused;
    stat([](const IterationRecord& r) { return r.travel_deg; }, s.travel_deg, unused);
    stat([](const IterationRecord& r) { return r.seconds_select + r.seconds_label + r.seconds_train + r.seconds_eval; },
         s.seconds_total, unused);
    out.push_back(s);
  }
  return out;
}

}  // namespace alcal
