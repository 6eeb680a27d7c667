#pragma once
// A trained forward-kinematics model: the network and the input/output standardizers
// (thesis §4.2.2), and its versioned binary file format.
//
// Plain (the thesis): the network predicts the pose. Hybrid: the network predicts the
// correction of a kinematic base model's pose (the nominal or a DH-identified robot),
//   t = t_base(q) + dt(q),   R = R_base(q) · R(dq(q)),
// with dt [mm, base frame] and dq a unit quaternion (body frame) as its 7 outputs, so
// the network only learns what the kinematic model misses.
//
// Input features: the joint angles (the thesis), or (sin q, cos q) — 2·dof inputs, in
// which gravity torques and encoder harmonics are low-order products (hybrid models).
//
// File format (little-endian), version 2 (version 1 = the same without the base part):
//   "ALCALMLP" | u32 version | u32 count, u32 sizes[count] | u8 activation, u8 pad[3],
//   f64 dropout | u64 n, f32 params[n] | u32 d_in, f64 mean[d_in], f64 std[d_in] |
//   u32 d_out, f64 mean[d_out], f64 std[d_out] | u8 flags (bit 0 hybrid, bit 1 sin/cos
//   features) | [hybrid: base robot: u32 name size,
//   name, f64 base R (row-major 3×3) and t, u32 links, per link f64 a, d, alpha, offset,
//   u8 fixed, f64 fixed_value, min, max [version 3: u8 origin shape, u8 prismatic, f64
//   origin R (row-major 3×3), origin t, axis]] |
//   u64 FNV-1a hash of all bytes before it.
// Version 3 is written when the base robot has URDF joints (origin links), version 2
// otherwise; every version is read.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <string_view>

#include "alcal/data/standardizer.hpp"
#include "alcal/kinematics/dh_chain.hpp"
#include "alcal/nn/mlp.hpp"

namespace alcal {

enum class InputFeatures : std::uint8_t { Angles = 0, SinCos = 1 };

struct Model;

// Scratch space of allocation-free pose predictions, for up to `capacity`
// configurations a call; allocated once (the network's activations and the
// standardized inputs and outputs).
class PoseWorkspace {
 public:
  PoseWorkspace(const Model& m, Eigen::Index capacity);
  Eigen::Index capacity() const { return net_.capacity(); }

 private:
  friend struct Model;
  MlpWorkspace<float> net_;
  Eigen::MatrixXf inputs_, outputs_;
};

struct Model {
  Mlp<float> net;
  Standardizer input, output;                  // input: of the features
  std::optional<DhChain> base = std::nullopt;  // set: a hybrid model correcting this robot's poses
  InputFeatures features = InputFeatures::Angles;

  int joints() const { return features == InputFeatures::SinCos ? input.size() / 2 : input.size(); }
  // The features of configurations Q (joints() × N [rad]), not standardized.
  Eigen::MatrixXd input_features(const Eigen::MatrixXd& Q) const;
  // The standardized network input of one configuration q into `out` (input.size() floats).
  void standardized_input(const double* q, float* out) const;

  // What the network is trained to output for measured poses Y at configurations Q
  // (7 × N raw): the poses, or (hybrid) their corrections from the base poses.
  Eigen::MatrixXd network_targets(const Eigen::MatrixXd& Q, const Eigen::MatrixXd& Y) const;
  // The same, standardized: training targets, and iGS's label distances.
  Eigen::MatrixXf standardize_labels(const Eigen::MatrixXd& Q, const Eigen::MatrixXd& Y) const;
  Eigen::VectorXd standardized_label(const double* q, const Vector7d& pose) const;

  // Standardized float network inputs for configurations Q (dof × N, [rad]).
  Eigen::MatrixXf standardize_inputs(const Eigen::MatrixXd& Q) const;
  Eigen::MatrixXf standardize_outputs(const Eigen::MatrixXd& Y) const;
  // Network outputs for standardized inputs (outputs × N), no dropout; OpenMP over
  // fixed blocks of columns, so the bytes do not depend on `threads`.
  Eigen::MatrixXf predict_standardized(const Eigen::MatrixXf& X, int threads = 1) const;
  // Poses (7 × N: mm and a unit quaternion with qw >= 0) for configurations Q [rad].
  // `clip` applies the thesis's rule (quaternion components > 1 set to 1) first (plain
  // models only).
  Eigen::MatrixXd predict_poses(const Eigen::MatrixXd& Q, int threads = 1, bool clip = false) const;
  // The same for the n <= ws.capacity() configurations at Q (joints() × n, column-major)
  // into P (network outputs × n), without touching the heap: the path of predict_poses
  // and of an embedded controller's loop.
  void predict_poses(const double* Q, Eigen::Index n, double* P, PoseWorkspace& ws,
                     bool clip = false) const;
  void predict_pose(const double* q, double* pose, PoseWorkspace& ws, bool clip = false) const {
    predict_poses(q, 1, pose, ws, clip);
  }
};

// The output standardizer of a hybrid network from corrections D (7 × N, N >= 1):
// zero mean, one scale for the three position components and one for the quaternion's
// vector part (their rms, floored), qw fixed at mean 1 and std 1 — so a zero network
// output is exactly the base model.
Standardizer correction_standardizer(const Eigen::MatrixXd& D);

// A hybrid model with sin/cos features that is exactly its base robot until trained:
// a new network of `config` (input size set to 2·dof) with its output layer zeroed, the
// input standardizer fitted on the features of Q, and a placeholder corrections scale
// (set it with correction_standardizer once corrections are measured).
Model hybrid_model(MlpConfig config, const Eigen::MatrixXd& Q, DhChain base, Rng& rng);

std::string serialize_model(const Model& m);
// Throws FileError naming `source` and what is wrong: magic, version, sizes, a
// truncated file, a bad checksum, non-finite values, trailing bytes.
Model deserialize_model(std::string_view bytes, const std::string& source);
void save_model(const std::string& path, const Model& m);  // atomic
Model load_model(const std::string& path);

}  // namespace alcal
