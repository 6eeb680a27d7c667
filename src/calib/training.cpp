#include "alcal/calib/training.hpp"

#include "alcal/calib/model_strategy.hpp"
#include "alcal/core/error.hpp"
#include "alcal/core/rng.hpp"

namespace alcal {

TrainedModel train_model(const Eigen::MatrixXd& Q, const Eigen::MatrixXd& Y,
                         const ModelTrainingOptions& options, const Model* start,
                         const DhChain* hybrid_base, const Eigen::MatrixXd* VQ,
                         const Eigen::MatrixXd* VY, const EpochCallback& on_epoch) {
  if (start && hybrid_base)
    throw ConfigError("train_model: give either a model to continue or a hybrid base, not both");
  if (Q.cols() != Y.cols())
    throw ConfigError("train_model: " + std::to_string(Q.cols()) + " configurations but " +
                      std::to_string(Y.cols()) + " poses");
  if ((VQ == nullptr) != (VY == nullptr) || (VQ && VQ->cols() != VY->cols()))
    throw ConfigError("train_model: the validation configurations and poses differ in number");
  const Eigen::Index joints = start ? start->joints() : hybrid_base ? hybrid_base->dof() : Q.rows();
  if (joints != Q.rows())
    throw ConfigError(std::string("train_model: the ") + (start ? "model" : "hybrid base robot") +
                      " takes " + std::to_string(joints) + " joints, the configurations have " +
                      std::to_string(Q.rows()));
  const Preset preset = preset_by_name(options.preset);
  Rng rng(options.seed);
  const bool fresh = start == nullptr;
  TrainedModel out{!fresh         ? *start
                   : !hybrid_base ? Model{Mlp<float>(preset.network, rng), Standardizer::fit(Q),
                                          Standardizer::fit(Y)}
                                  : hybrid_model(preset.residual_network, Q, *hybrid_base, rng),
                   {}};
  Model& model = out.model;
  if (hybrid_base) model.output = correction_standardizer(model.network_targets(Q, Y));
  // A hybrid model's correction network trains for the preset's residual steps.
  TrainOptions t = model.base ? preset.residual : fresh ? preset.pretrain : preset.calibrate;
  if (model.base) t.epochs = epochs_for_steps(preset.residual_steps, long(Q.cols()), t.batch_size);
  if (options.epochs) t.epochs = *options.epochs;
  if (options.batch_size) t.batch_size = *options.batch_size;
  if (options.learning_rate) t.learning_rate = *options.learning_rate;
  t.patience = options.patience;
  t.threads = options.threads;
  validate(t);
  const bool validated = VQ && VQ->cols() > 0;
  Adam<float> adam(model.net.num_params(), preset.adam);
  if (model.base) {  // the correction network trains as in calibrate's hybrid model kind
    out.report =
        train_correction(model, adam, Q, Y, t, validated ? 0 : preset.residual_holdout, rng,
                         on_epoch, validated ? VQ : nullptr, validated ? VY : nullptr);
  } else {  // standardized once here, for the plain network only
    Eigen::MatrixXf Xv, Zv;
    if (validated) {
      Xv = model.standardize_inputs(*VQ);
      Zv = model.standardize_labels(*VQ, *VY);
    }
    out.report = train(model.net, adam, model.standardize_inputs(Q), model.standardize_labels(Q, Y),
                       t, rng, on_epoch, validated ? &Xv : nullptr, validated ? &Zv : nullptr);
  }
  return out;
}

}  // namespace alcal
