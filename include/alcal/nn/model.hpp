#pragma once
// A trained forward-kinematics model: the network and the input/output standardizers
// (thesis §4.2.2), and its versioned binary file format.
//
// File format (little-endian), version 1:
//   "ALCALMLP" | u32 version | u32 count, u32 sizes[count] | u8 activation, u8 pad[3],
//   f64 dropout | u64 n, f32 params[n] | u32 d_in, f64 mean[d_in], f64 std[d_in] |
//   u32 d_out, f64 mean[d_out], f64 std[d_out] | u64 FNV-1a hash of all bytes before it.
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "alcal/data/standardizer.hpp"
#include "alcal/nn/mlp.hpp"

namespace alcal {

struct Model {
  Mlp<float> net;
  Standardizer input, output;

  // Standardized float inputs for configurations Q (dof × N, [rad]).
  Eigen::MatrixXf standardize_inputs(const Eigen::MatrixXd& Q) const;
  Eigen::MatrixXf standardize_outputs(const Eigen::MatrixXd& Y) const;
  // Network outputs for standardized inputs (outputs × N), no dropout; OpenMP over
  // fixed blocks of columns, so the bytes do not depend on `threads`.
  Eigen::MatrixXf predict_standardized(const Eigen::MatrixXf& X, int threads = 1) const;
  // Poses (7 × N: mm and a unit quaternion with qw >= 0) for configurations Q [rad].
  // `clip` applies the thesis's rule (quaternion components > 1 set to 1) first.
  Eigen::MatrixXd predict_poses(const Eigen::MatrixXd& Q, int threads = 1, bool clip = false) const;
};

std::string serialize_model(const Model& m);
// Throws FileError naming `source` and what is wrong: magic, version, sizes, a
// truncated file, a bad checksum, non-finite values, trailing bytes.
Model deserialize_model(std::string_view bytes, const std::string& source);
void save_model(const std::string& path, const Model& m);  // atomic
Model load_model(const std::string& path);

}  // namespace alcal
