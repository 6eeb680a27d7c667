#pragma once
// Pool-based active-learning selectors (thesis §3.2.4, §4.5.1): choose a batch of k
// configurations from a pool of candidates, in pick order. Picked points leave the pool.
//   Random — k distinct pool points uniformly.
//   GSx    — greedy sampling on the input (Alg. 3.1, Eq. 3.35–3.38): repeatedly the pool
//            point whose minimum distance to T ∪ B is largest.
//   iGS    — improved greedy sampling (Alg. 3.2, Eq. 3.39–3.41): maximize
//            min_k d^x_nk · d^y_nk with d^y between the labels of T ∪ B and the model's
//            predictions (standardized outputs); each pick is labeled at once.
//   McD    — Monte-Carlo dropout (Eq. 3.42): the k points of largest summed std over T
//            stochastic passes, computed once per batch.
//   McD-diverse — a non-redundant McD batch (pool mode): the m most uncertain points,
//            then farthest-point selection among them maximizing min-distance · u^w.
//   MaxDet  — D-optimal design (greedy_design.hpp) on block features of the model: each
//            pick maximizes log det of the information added to that of T ∪ B.
//   BAIT    — I-optimal design: each pick most reduces the mean predicted variance over
//            the pool (a seeded subsample of it).
//   LCMD    — largest-cluster maximum distance in feature space (lcmd.hpp), the measured
//            poses as the first centres.
//   auto    — the model-robust design (model_robust.hpp): maxdet on the Jacobian while
//            the measured poses fit the kinematic model to the noise, else kernel herding
//            (a batch that, with the measured poses, matches the candidates' distribution).
// Feature maps of the design selectors (MaxDet, BAIT, LCMD): `jacobian`
// (jacobian_features.hpp), the pose Jacobian with respect to the identifiable DH
// parameters at the current estimate (SelectionInputs::kinematics), re-linearized at
// every call; `grad` and `last` (network_features.hpp), the network's sketched parameter
// gradients or last hidden layer (SelectionInputs::model); `combined`, [jacobian | grad]
// of a hybrid model in one block. `auto`: jacobian wherever there is a kinematic model,
// else grad.
// GSx and iGS keep each pool point's current minimum and update it with the newly
// picked point only: O(N·d) time per pick and O(N) memory, never an N×N matrix.
// Argmax ties go to the lowest pool index, so every thread count gives the same picks.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "alcal/core/rng.hpp"
#include "alcal/model/model.hpp"
#include "alcal/nn/mc_dropout.hpp"
#include "alcal/select/greedy_design.hpp"
#include "alcal/select/jacobian_features.hpp"
#include "alcal/select/labeler.hpp"
#include "alcal/select/measurement_features.hpp"
#include "alcal/select/model_robust.hpp"
#include "alcal/select/network_features.hpp"

namespace alcal {

enum class Method { Random, Gsx, Igs, Mcd, McdDiverse, MaxDet, Bait, Lcmd, Auto };
// "random", "gsx", "igs", "mcd", "mcd-diverse", "maxdet", "bait", "lcmd", "auto"; throws
// ConfigError
Method method_from_string(const std::string& name);
std::string to_string(Method m);
// maxdet, bait, lcmd and auto: the selectors that value a pose by its features
// (method_registry.hpp holds what each method needs and supports).
bool is_design_method(Method m);

// The features a design selector measures information in.
enum class FeatureMap { Auto, Jacobian, Grad, Last, Combined };
// "auto", "jacobian", "grad", "last", "combined"; throws ConfigError
FeatureMap feature_map_from_string(const std::string& name);
std::string to_string(FeatureMap f);

inline constexpr Eigen::Index kBaitTargets = 2000;

struct DesignSettings {
  FeatureMap features = FeatureMap::Auto;
  double ridge = kDesignRidge;  // relative prior precision (GreedyDesignOptions::ridge)
  Eigen::Index bait_targets = kBaitTargets;  // pool points whose mean predicted variance
                                             // BAIT reduces (0: all)
  Eigen::Index basis_sample = 500;           // configurations that find the identifiable subspace
  JacobianFeatureOptions jacobian;           // noise σ of the rows' weights
  Eigen::Index sketch_dim = kSketchDim;      // p of grad (and combined's grad part), >= 1
  bool exchange = false;  // maxdet, bait: the exchange pass after the greedy batch
};
void validate(const DesignSettings& d);  // throws FieldError naming the member
// Whether a method reads the current model (predictions or MC-dropout passes).
bool needs_model(Method m);

struct SelectorOptions {
  Method method = Method::Random;
  // Per-joint factor applied to input differences before distances: empty = raw joint
  // radians (the thesis); 1/(max - min) normalizes each joint by its range.
  Eigen::VectorXd input_scale;
  int mc_passes = kMcPasses;  // McD's T
  // McD-diverse: candidates m (0: 5·k) and the uncertainty exponent w. m = k gives McD's
  // batch; m = pool size with w = 0 gives GSx.
  Eigen::Index diverse_candidates = 0;
  double uncertainty_weight = 1.0;
  // Cost-sensitive selection (Cunha et al. 2021): each pick maximizes utility − λ·||q −
  // q_previous|| [λ in utility units per rad], q_previous the last pick (or the last
  // measured configuration). 0: off (the thesis).
  double movement_penalty = 0;
  DesignSettings design;  // maxdet, bait
  int threads = 1;
};

// Candidates (dof × N, [rad]) and which of them are already taken.
class Pool {
 public:
  explicit Pool(Eigen::MatrixXd candidates);
  const Eigen::MatrixXd& candidates() const { return Q_; }
  Eigen::Index size() const { return Q_.cols(); }
  Eigen::Index available() const { return available_; }
  bool taken(Eigen::Index i) const { return taken_[std::size_t(i)] != 0; }
  void take(Eigen::Index i);

 private:
  Eigen::MatrixXd Q_;
  std::vector<std::uint8_t> taken_;
  Eigen::Index available_;
};

// The chosen batch in pick order.
struct Selection {
  std::vector<Eigen::Index> indices;     // pool columns (-1 for synthesized points)
  Eigen::MatrixXd Q;                     // dof × k [rad]
  Eigen::MatrixXd Y;                     // 7 × k labels obtained while selecting (iGS), else empty
  std::optional<RobustDesignPlan> plan;  // auto: the regime the batch was chosen in
};

// What a selector may look at: the labeled set T (configurations dof × n, poses 7 × n),
// the current model (iGS, McD), the labeler (iGS labels each pick at once) and the
// current kinematic estimate (maxdet and bait with jacobian features). When the cell
// measures targets in a sensor frame, `measurements` replaces the kinematic estimate and
// the poses: the jacobian features are then the measurement Jacobian's, and labeled_Y
// may be null (the measured rows are in measurements->measured).
struct SelectionInputs {
  const Eigen::MatrixXd* labeled_Q = nullptr;
  const Eigen::MatrixXd* labeled_Y = nullptr;
  const Model* model = nullptr;
  Labeler* labeler = nullptr;
  const DhChain* kinematics = nullptr;
  const MeasurementDesign* measurements = nullptr;
};

// Chooses k points of `pool` and marks them taken. Throws ConfigError when k exceeds
// the available points, the pool is empty, dimensions disagree, or iGS/McD lack a
// model (iGS also a labeler).
Selection select_from_pool(const SelectorOptions& options, Pool& pool,
                           const SelectionInputs& inputs, Eigen::Index k, Rng& rng);

}  // namespace alcal
