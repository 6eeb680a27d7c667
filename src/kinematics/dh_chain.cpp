#include "alcal/kinematics/dh_chain.hpp"

#include <cmath>

#include "alcal/core/error.hpp"

namespace alcal {
namespace {

// Right-multiplies the frame (R, p) by one DH link with joint angle theta:
// R·Rz(θ) mixes columns 0 and 1, the translation R·(a cθ, a sθ, d) = a·c0' + d·c2,
// then ·Rx(α) mixes columns 1 and 2. About 40 flops, no temporaries.
inline void apply_link(Eigen::Matrix3d& R, Eigen::Vector3d& p, double ct, double st, double a,
                       double d, double ca, double sa) {
  const Eigen::Vector3d c0 = ct * R.col(0) + st * R.col(1);
  const Eigen::Vector3d c1 = ct * R.col(1) - st * R.col(0);
  p += a * c0 + d * R.col(2);
  const Eigen::Vector3d c2 = ca * R.col(2) - sa * c1;
  R.col(0) = c0;
  R.col(1) = ca * c1 + sa * R.col(2);
  R.col(2) = c2;
}

}  // namespace

FkWorkspace::FkWorkspace(const DhChain& chain) : frames(chain.num_links() + 1) {}

DhChain::DhChain(std::vector<DhLink> links, Pose base, std::string name)
    : links_(std::move(links)), base_(std::move(base)), name_(std::move(name)) {
  if (links_.empty()) throw ConfigError("DhChain: the chain has no links");
  for (int i = 0; i < num_links(); ++i) {
    const DhLink& l = links_[i];
    if (!l.fixed) {
      if (!(l.min <= l.max))
        throw ConfigError("DhChain: link " + std::to_string(i) + ": min > max");
      active_.push_back(i);
    }
    cos_alpha_.push_back(std::cos(l.alpha));
    sin_alpha_.push_back(std::sin(l.alpha));
    cos_fixed_.push_back(std::cos(l.offset + l.fixed_value));
    sin_fixed_.push_back(std::sin(l.offset + l.fixed_value));
  }
  if (active_.empty()) throw ConfigError("DhChain: the chain has no active joint");
  lower_.resize(dof());
  upper_.resize(dof());
  for (int j = 0; j < dof(); ++j) {
    lower_[j] = links_[active_[j]].min;
    upper_[j] = links_[active_[j]].max;
  }
}

Pose DhChain::forward(const double* q) const {
  Pose T = base_;
  int j = 0;
  for (int i = 0; i < num_links(); ++i) {
    const DhLink& l = links_[i];
    double ct = cos_fixed_[i], st = sin_fixed_[i];
    if (!l.fixed) {
      const double theta = l.offset + q[j++];
      ct = std::cos(theta);
      st = std::sin(theta);
    }
    apply_link(T.R, T.t, ct, st, l.a, l.d, cos_alpha_[i], sin_alpha_[i]);
  }
  return T;
}

void DhChain::forward_frames(const double* q, FkWorkspace& ws) const {
  ALCAL_ASSERT(static_cast<int>(ws.frames.size()) == num_links() + 1);
  ws.frames[0] = base_;
  int j = 0;
  for (int i = 0; i < num_links(); ++i) {
    const DhLink& l = links_[i];
    double ct = cos_fixed_[i], st = sin_fixed_[i];
    if (!l.fixed) {
      const double theta = l.offset + q[j++];
      ct = std::cos(theta);
      st = std::sin(theta);
    }
    ws.frames[i + 1] = ws.frames[i];
    apply_link(ws.frames[i + 1].R, ws.frames[i + 1].t, ct, st, l.a, l.d, cos_alpha_[i],
               sin_alpha_[i]);
  }
}

Eigen::MatrixXd DhChain::forward_batch(const Eigen::MatrixXd& Q, int threads) const {
  if (Q.rows() != dof())
    throw ConfigError("DhChain::forward_batch: expected " + std::to_string(dof()) +
                      " joint values per configuration, got " + std::to_string(Q.rows()));
  const Eigen::Index n = Q.cols();
  Eigen::MatrixXd out(7, n);
  (void)threads;
#pragma omp parallel for num_threads(threads) schedule(static) if (threads > 1)
  for (Eigen::Index c = 0; c < n; ++c) out.col(c) = pose_vector(forward(Q.col(c).data()));
  return out;
}

int DhChain::first_outside_limits(const double* q, double tolerance) const {
  for (int j = 0; j < dof(); ++j)
    if (!(q[j] >= lower_[j] - tolerance && q[j] <= upper_[j] + tolerance)) return j;
  return -1;
}

}  // namespace alcal
