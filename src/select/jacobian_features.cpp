#include "alcal/select/jacobian_features.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>
#include <string>

#include "alcal/core/error.hpp"
#include "alcal/core/rng.hpp"

namespace alcal {

void validate(const JacobianFeatureOptions& o) {
  if (!(o.position_sigma_mm > 0))
    throw ConfigError("JacobianFeatureOptions::position_sigma_mm = " +
                      std::to_string(o.position_sigma_mm) + "; must be > 0");
  if (!(o.rotation_sigma_rad > 0))
    throw ConfigError("JacobianFeatureOptions::rotation_sigma_rad = " +
                      std::to_string(o.rotation_sigma_rad) + "; must be > 0");
  if (!(o.singular_cutoff > 0 && o.singular_cutoff < 1))
    throw ConfigError("JacobianFeatureOptions::singular_cutoff = " +
                      std::to_string(o.singular_cutoff) + "; must be in (0, 1)");
}

JacobianFeatures::JacobianFeatures(const DhChain& chain, const Eigen::MatrixXd& basis_q,
                                   const JacobianFeatureOptions& o)
    : chain_(chain), o_(o) {
  validate(o);
  if (basis_q.rows() != chain.dof() || basis_q.cols() < 1)
    throw ConfigError("jacobian features: the basis sample must be " + std::to_string(chain.dof()) +
                      " x m with m >= 1, got " + std::to_string(basis_q.rows()) + " x " +
                      std::to_string(basis_q.cols()));
  IdentificationOptions io;
  io.include_fixed_links = o.include_fixed_links;
  params_ = identified_parameters(chain, io);
  const Eigen::Index P = Eigen::Index(params_.size()), m = basis_q.cols();
  Eigen::MatrixXd J(6 * m, P);
  for (Eigen::Index n = 0; n < m; ++n) {
    const Eigen::MatrixXd Jn = pose_jacobian(chain, basis_q.col(n).data(), params_);
    J.middleRows(6 * n, 3) = Jn.topRows(3) / o.position_sigma_mm;
    J.middleRows(6 * n + 3, 3) = Jn.bottomRows(3) / o.rotation_sigma_rad;
  }
  // The right singular vectors of the kept singular values span the identifiable part.
  const Eigen::BDCSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeThinV);
  const Eigen::VectorXd& s = svd.singularValues();
  Eigen::Index r = 0;
  while (r < s.size() && s[r] > o.singular_cutoff * s[0]) ++r;
  B_ = svd.matrixV().leftCols(r);
}

Eigen::MatrixXd JacobianFeatures::block(const double* q) const {
  const Eigen::MatrixXd JB = pose_jacobian(chain_, q, params_) * B_;
  Eigen::MatrixXd F(6, B_.cols());
  F.topRows(3) = JB.topRows(3) / o_.position_sigma_mm;
  F.bottomRows(3) = JB.bottomRows(3) / o_.rotation_sigma_rad;
  return F;
}

Eigen::MatrixXd JacobianFeatures::position_rows(const double* q) const {
  return pose_jacobian(chain_, q, params_).topRows(3) * B_;
}

BlockFeatures JacobianFeatures::features(const Eigen::MatrixXd& Q, int threads) const {
  if (Q.rows() != chain_.dof())
    throw ConfigError("jacobian features: configurations have " + std::to_string(Q.rows()) +
                      " joints, the robot " + std::to_string(chain_.dof()));
  BlockFeatures f;
  f.rows_per_candidate = 6;
  f.Phi.resize(6 * Q.cols(), B_.cols());
  (void)threads;  // unused without OpenMP
#pragma omp parallel for num_threads(threads) schedule(static) if (threads > 1)
  for (Eigen::Index n = 0; n < Q.cols(); ++n) f.block(n) = block(Q.col(n).data());
  return f;
}

LinearizedError predicted_position_error(const JacobianFeatures& jf, const Eigen::MatrixXd& Qm,
                                         const Eigen::MatrixXd& Qt, int threads) {
  if (Qt.cols() < 1) throw ConfigError("predicted_position_error: no test configurations");
  const Eigen::Index r = jf.rank();
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(r, r);
  for (Eigen::Index n = 0; n < Qm.cols(); ++n) {
    const Eigen::MatrixXd F = jf.block(Qm.col(n).data());
    A.noalias() += F.transpose() * F;
  }
  // A tiny ridge only keeps the factorization defined before every direction is measured.
  A.diagonal().array() += 1e-12 * std::max(1.0, A.diagonal().maxCoeff());
  const Eigen::LLT<Eigen::MatrixXd> llt(A);
  // Fixed standard normal draws: the expected norm of a 3-D Gaussian has no closed form.
  constexpr int kDraws = 4096;  // ±0.7 % on the expected norm
  Eigen::MatrixXd Z(3, kDraws);
  Rng rng(20240611);
  for (Eigen::Index i = 0; i < Z.size(); ++i) Z.data()[i] = rng.normal();
  Eigen::VectorXd mean_norm(Qt.cols()), trace(Qt.cols());
  (void)threads;  // unused without OpenMP
#pragma omp parallel for num_threads(threads) schedule(static) if (threads > 1)
  for (Eigen::Index t = 0; t < Qt.cols(); ++t) {
    const Eigen::MatrixXd Jp = jf.position_rows(Qt.col(t).data());  // 3 × r
    const Eigen::Matrix3d S = Jp * llt.solve(Jp.transpose());
    trace[t] = S.trace();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(0.5 * (S + S.transpose()));
    const Eigen::Matrix3d root =
        es.eigenvectors() * es.eigenvalues().cwiseMax(0).cwiseSqrt().asDiagonal();
    mean_norm[t] = (root * Z).colwise().norm().mean();
  }
  return {mean_norm.mean(), std::sqrt(trace.mean())};
}

}  // namespace alcal
