#include "alcal/calib/model_strategy.hpp"

#include <algorithm>
#include <numbers>
#include <vector>

#include "alcal/kinematics/dh_identification.hpp"
#include "alcal/kinematics/quaternion_lift.hpp"
#include "alcal/select/jacobian_features.hpp"

namespace alcal {

void ModelStrategy::pretrain(const Eigen::MatrixXd&, const Eigen::MatrixXd&, const EpochCallback&) {
}

bool ModelStrategy::has_uncertainty(Eigen::Index) const { return network() != nullptr; }

void ModelStrategy::annotate(IterationRecord&, const Eigen::MatrixXd&,
                             const Eigen::MatrixXd&) const {}

TrainReport train_correction(Model& model, Adam<float>& adam, const Eigen::MatrixXd& Q,
                             const Eigen::MatrixXd& Y, TrainOptions options, int holdout, Rng& rng,
                             const EpochCallback& on_epoch, const Eigen::MatrixXd* VQ,
                             const Eigen::MatrixXd* VY) {
  if (VQ && VY) {
    const Eigen::MatrixXf XV = model.standardize_inputs(*VQ),
                          YV = model.standardize_labels(*VQ, *VY);
    return train(model.net, adam, model.standardize_inputs(Q), model.standardize_labels(Q, Y),
                 options, rng, on_epoch, &XV, &YV);
  }
  if (holdout > 0 && Q.cols() >= 2 * holdout) {
    std::vector<Eigen::Index> fit, check;
    for (Eigen::Index j = 0; j < Q.cols(); ++j)
      (j % holdout == holdout - 1 ? check : fit).push_back(j);
    const Eigen::MatrixXd FQ = Q(Eigen::all, fit), FY = Y(Eigen::all, fit);
    const Eigen::MatrixXd CQ = Q(Eigen::all, check), CY = Y(Eigen::all, check);
    const Eigen::MatrixXf XC = model.standardize_inputs(CQ), YC = model.standardize_labels(CQ, CY);
    options.patience = options.epochs;  // keep the best epoch, never stop early
    return train(model.net, adam, model.standardize_inputs(FQ), model.standardize_labels(FQ, FY),
                 options, rng, on_epoch, &XC, &YC);
  }
  return train(model.net, adam, model.standardize_inputs(Q), model.standardize_labels(Q, Y),
               options, rng, on_epoch);
}

namespace {

// The measurement noise σ that weights the Jacobian's rows (the defaults when zero).
JacobianFeatureOptions noise_weights(const MeasurementNoise& noise) {
  JacobianFeatureOptions o;
  if (noise.position_mm > 0) o.position_sigma_mm = noise.position_mm;
  if (noise.rotation_deg > 0) o.rotation_sigma_rad = noise.rotation_deg * std::numbers::pi / 180;
  return o;
}

// The thesis's model: a network pretrained on the nominal robot, then trained on the
// measured set plus replay_ratio·|T| pretraining samples, one Adam state throughout.
// With the preset's continuous_quaternions, every target quaternion is put on the
// nominal chain's continuous branch first (kinematics/quaternion_lift.hpp).
class MlpStrategy final : public ModelStrategy {
 public:
  explicit MlpStrategy(const StrategyContext& x)
      : c_(x.config),
        nominal_(x.nominal),
        rng_(x.train),
        model_(initial_model(x)),
        adam_(model_.net.num_params(), c_.preset.adam) {}

  void pretrain(const Eigen::MatrixXd& Q, const Eigen::MatrixXd& Y,
                const EpochCallback& on_epoch) override {
    Qp_ = Q;
    Yp_ = targets(nominal_, Q, Y, c_);
    TrainOptions o = c_.preset.pretrain;
    o.threads = c_.threads;
    Adam<float> adam(model_.net.num_params(), c_.preset.adam);
    train(model_.net, adam, model_.standardize_inputs(Q), model_.standardize_outputs(Yp_), o, rng_,
          on_epoch);
  }

  void fit(const Eigen::MatrixXd& TQ, const Eigen::MatrixXd& TY, int,
           const EpochCallback& on_epoch) override {
    if (c_.preset.reset_optimizer_each_iteration) adam_.reset();
    const Eigen::Index replay = std::min<Eigen::Index>(
        Qp_.cols(), Eigen::Index(c_.preset.replay_ratio * double(TQ.cols())));
    Eigen::MatrixXd XQ(TQ.rows(), TQ.cols() + replay), XY(7, TQ.cols() + replay);
    XQ << TQ, Qp_.leftCols(replay);
    XY << targets(nominal_, TQ, TY, c_), Yp_.leftCols(replay);
    TrainOptions o = c_.preset.calibrate;
    o.threads = c_.threads;
    o.epochs = std::max(
        o.epochs, epochs_for_steps(c_.preset.calibrate_min_steps, long(XQ.cols()), o.batch_size));
    train(model_.net, adam_, model_.standardize_inputs(XQ), model_.standardize_outputs(XY), o, rng_,
          on_epoch);
  }

  Eigen::MatrixXd predict(const Eigen::MatrixXd& Q) const override {
    return model_.predict_poses(Q, c_.threads);
  }
  const Model* network() const override { return &model_; }

  // Standardizers from the nominal robot's poses of the standardizer samples (thesis §4.2.2).
  static Model initial_model(const StrategyContext& x) {
    Rng init = x.init;
    const Eigen::MatrixXd& Qs = x.standardizer_samples;
    return {Mlp<float>(x.config.preset.network, init), Standardizer::fit(Qs),
            Standardizer::fit(targets(x.nominal, Qs, x.nominal.forward_batch(Qs), x.config))};
  }

  // What the network learns for poses Y at Q: Y, or Y on the continuous branch.
  static Eigen::MatrixXd targets(const DhChain& nominal, const Eigen::MatrixXd& Q,
                                 Eigen::MatrixXd Y, const CalibrationConfig& c) {
    if (c.preset.continuous_quaternions) lift_quaternions(nominal, Q, Y);
    return Y;
  }

 private:
  const CalibrationConfig& c_;
  const DhChain& nominal_;
  Rng rng_;
  Model model_;
  Adam<float> adam_;
  Eigen::MatrixXd Qp_, Yp_;  // the pretraining samples, replayed
};

// The DH parameters identified from the measured poses (none: the nominal robot).
class DhStrategy final : public ModelStrategy {
 public:
  explicit DhStrategy(const StrategyContext& x)
      : c_(x.config), nominal_(x.nominal), identified_(x.nominal) {}

  void fit(const Eigen::MatrixXd& TQ, const Eigen::MatrixXd& TY, int,
           const EpochCallback&) override {
    identified_ = identify_dh(nominal_, TQ, TY, c_.model.identification).chain;
  }
  Eigen::MatrixXd predict(const Eigen::MatrixXd& Q) const override {
    return identified_.forward_batch(Q, c_.threads);
  }
  const DhChain* identified() const override { return &identified_; }

  // The linearized identification's prediction of the test error from the measured
  // configurations alone, beside the measured one (<out>.linearized.csv).
  void annotate(IterationRecord& record, const Eigen::MatrixXd& TQ,
                const Eigen::MatrixXd& Qtest) const override {
    const Eigen::MatrixXd basis = Qtest.leftCols(std::min<Eigen::Index>(500, Qtest.cols()));
    const LinearizedError p = predicted_position_error(
        JacobianFeatures(identified_, basis, noise_weights(c_.noise)), TQ, Qtest, c_.threads);
    record.predicted_mm = p.mean_position_mm;
    record.predicted_rms_mm = p.rms_position_mm;
  }

 private:
  const CalibrationConfig& c_;
  const DhChain& nominal_;
  DhChain identified_;
};

// A correction network over a DH model: the identified robot (re-identified after each
// batch) or the nominal one. No pretraining: a zero network is the DH model itself. A new
// correction network each batch, the scale of the corrections set by the first batch.
class HybridStrategy final : public ModelStrategy {
 public:
  explicit HybridStrategy(const StrategyContext& x)
      : c_(x.config),
        nominal_(x.nominal),
        Qs_(x.standardizer_samples),
        init_(x.init),
        rng_(x.train),
        identified_(x.nominal),
        model_(first_model(x)) {}

  void fit(const Eigen::MatrixXd& TQ, const Eigen::MatrixXd& TY, int iteration,
           const EpochCallback& on_epoch) override {
    if (c_.model.identifies_dh()) {
      identified_ = identify_dh(nominal_, TQ, TY, c_.model.identification).chain;
      model_.base = identified_;
    }
    if (!corrections_scaled_) {
      model_.output = correction_standardizer(model_.network_targets(TQ, TY));
      corrections_scaled_ = true;
    }
    TrainOptions o = c_.preset.residual;
    o.threads = c_.threads;
    o.epochs = epochs_for_steps(c_.preset.residual_steps, long(TQ.cols()), o.batch_size);
    // A new correction network each batch (the corrections' scale kept): better than
    // continuing from the last one (docs/model-kinds.md).
    Rng fresh = init_.fork(std::uint64_t(iteration));
    const Standardizer scale = model_.output;
    model_ = hybrid_model(c_.preset.residual_network, Qs_, *model_.base, fresh);
    model_.output = scale;
    Adam<float> adam(model_.net.num_params(), c_.preset.adam);
    train_correction(model_, adam, TQ, TY, o, c_.preset.residual_holdout, rng_, on_epoch);
  }

  Eigen::MatrixXd predict(const Eigen::MatrixXd& Q) const override {
    return model_.predict_poses(Q, c_.threads);
  }
  const Model* network() const override { return &model_; }
  const DhChain* identified() const override {
    return c_.model.identifies_dh() ? &identified_ : nullptr;
  }
  bool has_uncertainty(Eigen::Index measured) const override { return measured > 0; }

 private:
  // The initialization stream draws a plain network first (as every model kind does),
  // then the hybrid one.
  static Model first_model(const StrategyContext& x) {
    Rng init = x.init;
    const Mlp<float> unused(x.config.preset.network, init);
    return hybrid_model(x.config.preset.residual_network, x.standardizer_samples, x.nominal, init);
  }

  const CalibrationConfig& c_;
  const DhChain& nominal_;
  const Eigen::MatrixXd& Qs_;
  Rng init_, rng_;
  DhChain identified_;
  Model model_;
  bool corrections_scaled_ = false;
};

}  // namespace

std::unique_ptr<ModelStrategy> make_model_strategy(const StrategyContext& x) {
  switch (x.config.model.kind) {
    case ModelKind::Mlp:
      return std::make_unique<MlpStrategy>(x);
    case ModelKind::Hybrid:
      return std::make_unique<HybridStrategy>(x);
    case ModelKind::Dh:
      return std::make_unique<DhStrategy>(x);
  }
  return nullptr;
}

}  // namespace alcal
