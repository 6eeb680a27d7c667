#pragma once
// The model-robust design of `--method auto`. Which design pays depends on whether the
// parametric model holds: a D-optimal design is best where it does, and where it does not
// it gathers the poses of extreme leverage, where the unmodelled error is largest, and the
// fit carries that bias to every other configuration. So auto tests the fit first:
//   the lack of fit — the measured poses' residuals against the current kinematic
//     estimate, in units of the noise variance, with the fitted parameters' degrees of
//     freedom taken out: s² ≈ 1 when only noise is left;
//   parametric regime (s² within three standard errors of 1, for position and rotation):
//     maxdet on the Jacobian features;
//   robust regime (s² above that; also before any pose is measured, the prior regime, and
//     for a model without kinematics): kernel herding, a batch whose configurations, with
//     those measured, match the distribution of the candidates (the pool, or a uniform
//     sample of the box) in the discrepancy's kernel. A least-squares fit to a
//     representative sample is biased as little as one to a random sample, and the
//     herded sample is more even than a random one.
// The kernel is Gaussian on the joints scaled to their range, approximated by random
// Fourier features.
#include <Eigen/Core>
#include <limits>
#include <string>

#include "alcal/kinematics/dh_chain.hpp"
#include "alcal/select/block_features.hpp"

namespace alcal {

enum class DesignRegime { Prior, Parametric, Robust };
std::string to_string(DesignRegime r);  // "prior", "parametric", "robust"

// The mean squared residual of the measured poses' position and rotation rows, each
// over σ², with the parameters' degrees of freedom taken out (1: at the noise level).
// NaN when there are no more rows than parameters.
struct LackOfFit {
  double position = std::numeric_limits<double>::quiet_NaN();
  double rotation = std::numeric_limits<double>::quiet_NaN();
  double degrees_of_freedom = 0;  // of each of the two groups
};

// Residuals of poses Y (7 × n) at configurations Q (dof × n) against `kinematics`, which
// was fitted to them with `parameters` identifiable parameters.
LackOfFit lack_of_fit(const DhChain& kinematics, const Eigen::MatrixXd& Q, const Eigen::MatrixXd& Y,
                      double position_sigma_mm, double rotation_sigma_rad, Eigen::Index parameters,
                      int threads = 1);

struct RobustDesignPlan {
  DesignRegime regime = DesignRegime::Prior;
  LackOfFit fit;
};
// The regime a lack of fit calls for (no measured poses: an unknown `fit`, the prior).
RobustDesignPlan plan_robust_design(const LackOfFit& fit);

inline constexpr Eigen::Index kHerdingFeatures = 512;  // random Fourier features
inline constexpr double kHerdingLengthscale = 0.5;     // in units of each joint's range

// ψ(q) = c / |c|, c = cos(Ω u + b), u the joints scaled to [0, 1] over `lower`..`upper`,
// Ω ~ N(0, I/ℓ²) and b ~ U(0, 2π) from a fixed seed, so that ψ(q)ᵀψ(q') approximates
// exp(−|u − u'|² / 2ℓ²) the same way for every call, seed and thread count. Unit length:
// unnormalized random features vary in length by about 1/sqrt(2D) from one configuration
// to the next, and herding would prefer the long ones (measured: a bias worse than Random).
class KernelFeatures {
 public:
  KernelFeatures(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper,
                 Eigen::Index count = kHerdingFeatures, double lengthscale = kHerdingLengthscale);
  Eigen::Index count() const { return b_.size(); }
  Eigen::VectorXd at(const double* q) const;           // D
  Eigen::MatrixXd of(const Eigen::MatrixXd& Q) const;  // D × N

 private:
  Eigen::VectorXd lower_, inv_range_;
  Eigen::MatrixXd omega_;  // D × dof
  Eigen::VectorXd b_;
};

// Kernel herding (Chen, Welling & Smola 2010): each pick maximizes
// ψ(q)ᵀ μ − ψ(q)ᵀ S / (n + 1), μ the mean feature of the target distribution, S the
// sum over the n configurations in the design so far (measured and picked).
class KernelHerding {
 public:
  // target: the features (D × M, M ≥ 1) of configurations that sample the distribution;
  // measured: those of the configurations already in the design (D × n, n may be 0).
  KernelHerding(const Eigen::MatrixXd& target, const Eigen::MatrixXd& measured);
  double score(const Eigen::VectorXd& psi) const;
  // Every candidate's score (Psi: D × N).
  Eigen::VectorXd scores(const Eigen::MatrixXd& Psi) const;
  void add(const Eigen::VectorXd& psi);

 private:
  Eigen::VectorXd mean_, sum_;
  double n_ = 0;
};

}  // namespace alcal
