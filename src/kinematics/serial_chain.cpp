#include "alcal/kinematics/serial_chain.hpp"

#include <Eigen/Geometry>
#include <cmath>

#include "alcal/core/error.hpp"
#include "alcal/kinematics/joint_errors.hpp"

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

// T ← T·P.
inline void compose_in_place(Pose& T, const Pose& P) {
  T.t += T.R * P.t;
  T.R = T.R * P.R;
}

// The motion of an origin link about / along z: Rz(v) or Tz(v).
inline void apply_z_motion(Pose& T, double v, bool prismatic) {
  if (prismatic) {
    T.t += v * T.R.col(2);
    return;
  }
  const double c = std::cos(v), s = std::sin(v);
  const Eigen::Vector3d c0 = c * T.R.col(0) + s * T.R.col(1);
  T.R.col(1) = c * T.R.col(1) - s * T.R.col(0);
  T.R.col(0) = c0;
}

Pose axis_motion(const Eigen::Vector3d& axis, double v, bool prismatic) {
  Pose M;
  if (prismatic)
    M.t = v * axis;
  else
    M.R = Eigen::AngleAxisd(v, axis).toRotationMatrix();
  return M;
}

bool finite(const Pose& p) { return p.R.allFinite() && p.t.allFinite(); }

}  // namespace

ChainLink joint_link(const Pose& origin, const Eigen::Vector3d& axis, double min, double max,
                     bool prismatic) {
  ChainLink l;
  l.shape = LinkShape::Origin;
  l.origin = origin;
  l.axis = axis;
  l.prismatic = prismatic;
  l.min = min, l.max = max;
  return l;
}

ChainLink fixed_link(const Pose& origin) {
  ChainLink l;
  l.shape = LinkShape::Origin;
  l.origin = origin;
  l.fixed = true;
  return l;
}

FkWorkspace::FkWorkspace(const SerialChain& chain) : frames(chain.num_links() + 1) {}

SerialChain::SerialChain(std::vector<ChainLink> links, Pose base, std::string name)
    : links_(std::move(links)), base_(std::move(base)), name_(std::move(name)) {
  if (links_.empty()) throw ConfigError("SerialChain: the chain has no links");
  if (!finite(base_)) throw ConfigError("SerialChain: the base transform is not finite");
  steps_.resize(links_.size());
  for (int i = 0; i < num_links(); ++i) {
    ChainLink& l = links_[i];
    const std::string which = "SerialChain: link " + std::to_string(i);
    if (!std::isfinite(l.a) || !std::isfinite(l.d) || !std::isfinite(l.alpha) ||
        !std::isfinite(l.offset) || !std::isfinite(l.fixed_value) || !std::isfinite(l.min) ||
        !std::isfinite(l.max))
      throw ConfigError(which + ": a parameter is not finite");
    if (!(l.mass_kg >= 0 && std::isfinite(l.mass_kg)))
      throw ConfigError(which + ": its load's mass is negative or not finite");
    if (!l.moment_kg_mm.allFinite())
      throw ConfigError(which + ": its load's mass moment is not finite");
    if (!l.fixed) {
      if (!(l.min <= l.max)) throw ConfigError(which + ": min > max");
      active_.push_back(i);
    }
    cos_alpha_.push_back(std::cos(l.alpha));
    sin_alpha_.push_back(std::sin(l.alpha));
    cos_fixed_.push_back(std::cos(l.offset + l.fixed_value));
    sin_fixed_.push_back(std::sin(l.offset + l.fixed_value));
    if (l.shape == LinkShape::Dh) continue;
    all_dh_ = false;
    if (!finite(l.origin) || !l.axis.allFinite())
      throw ConfigError(which + ": the origin or the axis is not finite");
    if (!((l.origin.R.transpose() * l.origin.R - Eigen::Matrix3d::Identity()).norm() <= 1e-9 &&
          l.origin.R.determinant() > 0))
      throw ConfigError(which + ": the origin rotation is not a rotation matrix");
    if (!(l.axis.norm() > 1e-12)) throw ConfigError(which + ": the joint axis is zero");
    l.axis.normalize();
    OriginStep& s = steps_[std::size_t(i)];
    if (l.fixed) {
      s.fixed_part = l.origin.compose(axis_motion(l.axis, l.offset + l.fixed_value, l.prismatic));
    } else if (l.axis == Eigen::Vector3d::UnitZ()) {
      s.fixed_part = l.origin;
    } else {
      const Eigen::Matrix3d S =
          Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), l.axis).toRotationMatrix();
      s.fixed_part = {l.origin.R * S, l.origin.t};
      s.axis_back = S.transpose();
      s.has_axis_back = true;
    }
  }
  if (active_.empty()) throw ConfigError("SerialChain: the chain has no active joint");
  lower_.resize(dof());
  upper_.resize(dof());
  for (int j = 0; j < dof(); ++j) {
    lower_[j] = links_[active_[j]].min;
    upper_[j] = links_[active_[j]].max;
  }
}

inline void SerialChain::apply(int i, const double* q, int& j, Pose& T) const {
  const ChainLink& l = links_[std::size_t(i)];
  if (l.shape == LinkShape::Dh) {
    double ct = cos_fixed_[i], st = sin_fixed_[i];
    if (!l.fixed) {
      const double theta = l.offset + q[j++];
      ct = std::cos(theta);
      st = std::sin(theta);
    }
    apply_link(T.R, T.t, ct, st, l.a, l.d, cos_alpha_[i], sin_alpha_[i]);
    return;
  }
  const OriginStep& s = steps_[std::size_t(i)];
  compose_in_place(T, s.fixed_part);
  if (l.fixed) return;
  apply_z_motion(T, l.offset + q[j++], l.prismatic);
  if (s.has_axis_back) T.R = T.R * s.axis_back;
}

bool SerialChain::has_loads() const {
  for (const ChainLink& l : links_)
    if (l.mass_kg > 0) return true;
  return false;
}

SerialChain SerialChain::with_gravity(const Eigen::Vector3d& g) const {
  if (!g.allFinite()) throw ConfigError("SerialChain: gravity is not finite");
  SerialChain c = *this;
  c.gravity_ = g;
  if (joint_errors_ && joint_errors_->gravity != g) {  // the deflection carries the new gravity
    auto e = std::make_shared<JointErrors>(*joint_errors_);
    e->gravity = g;
    c.joint_errors_ = std::move(e);
  }
  return c;
}

SerialChain SerialChain::with_joint_errors(std::shared_ptr<const JointErrors> errors) const {
  SerialChain c = *this;
  c.joint_errors_ = std::move(errors);
  if (!c.joint_errors_) return c;
  const JointErrors& e = *c.joint_errors_;
  const std::vector<JointErrorTerm> expected = joint_error_terms(*this, e.shape);
  bool same = expected.size() == e.terms.size() && e.values.size() == Eigen::Index(e.terms.size());
  for (std::size_t p = 0; same && p < expected.size(); ++p)
    same = term_name(expected[p]) == term_name(e.terms[p]);
  if (!same)
    throw ConfigError("SerialChain: the joint errors have " + std::to_string(e.values.size()) +
                      " values for terms that are not those of this chain's " +
                      std::to_string(expected.size()));
  if (!e.values.allFinite() || !e.gravity.allFinite())
    throw ConfigError("SerialChain: a joint error value or gravity is not finite");
  if (e.gravity != gravity_)
    throw ConfigError("SerialChain: the joint errors' gravity is not the chain's");
  // The joints form's loads: the links' (the payload on the last), as written in files.
  if (e.shape.compliance == ComplianceForm::Joints) {
    const std::vector<LinkLoad> expected_loads = zero_joint_errors(*this, e.shape).loads;
    bool equal = e.loads.size() == expected_loads.size();
    for (std::size_t k = 0; equal && k < e.loads.size(); ++k)
      equal = e.loads[k].mass_kg == expected_loads[k].mass_kg &&
              e.loads[k].moment_kg_mm == expected_loads[k].moment_kg_mm;
    if (!equal) throw ConfigError("SerialChain: the joint errors' loads are not the links' loads");
  }
  return c;
}

Eigen::VectorXd SerialChain::joint_angles(const double* q) const {
  Eigen::VectorXd angles = Eigen::Map<const Eigen::VectorXd>(q, dof());
  if (!joint_errors_) return angles;
  const JointErrors& e = *joint_errors_;
  FkWorkspace ws(*this);
  bool compliance = false;
  for (const JointErrorTerm& t : e.terms) compliance |= t.compliance();
  if (compliance) geometric_frames(q, ws);
  Eigen::VectorXd r(e.values.size());
  joint_error_regressors(*this, e, q, ws, r);
  for (std::size_t p = 0; p < e.terms.size(); ++p)
    angles[e.terms[p].joint] += r[Eigen::Index(p)] * e.values[Eigen::Index(p)];
  return angles;
}

Pose SerialChain::forward(const double* q) const {
  if (joint_errors_) {
    const Eigen::VectorXd angles = joint_angles(q);
    FkWorkspace ws(*this);
    geometric_frames(angles.data(), ws);
    return ws.frames.back();
  }
  Pose T = base_;
  int j = 0;
  for (int i = 0; i < num_links(); ++i) apply(i, q, j, T);
  return T;
}

void SerialChain::forward_frames(const double* q, FkWorkspace& ws) const {
  if (joint_errors_) {
    const Eigen::VectorXd angles = joint_angles(q);
    geometric_frames(angles.data(), ws);
    return;
  }
  geometric_frames(q, ws);
}

void SerialChain::geometric_frames(const double* q, FkWorkspace& ws) const {
  ALCAL_ASSERT(static_cast<int>(ws.frames.size()) == num_links() + 1);
  ws.frames[0] = base_;
  int j = 0;
  for (int i = 0; i < num_links(); ++i) {
    ws.frames[i + 1] = ws.frames[i];
    apply(i, q, j, ws.frames[i + 1]);
  }
}

Eigen::MatrixXd SerialChain::forward_batch(const Eigen::MatrixXd& Q, int threads) const {
  if (Q.rows() != dof())
    throw ConfigError("SerialChain::forward_batch: expected " + std::to_string(dof()) +
                      " joint values per configuration, got " + std::to_string(Q.rows()));
  const Eigen::Index n = Q.cols();
  Eigen::MatrixXd out(7, n);
  (void)threads;
#pragma omp parallel for num_threads(threads) schedule(static) if (threads > 1)
  for (Eigen::Index c = 0; c < n; ++c) out.col(c) = pose_vector(forward(Q.col(c).data()));
  return out;
}

void SerialChain::joint_axis(int i, const FkWorkspace& ws, Eigen::Vector3d& axis,
                             Eigen::Vector3d& point) const {
  const ChainLink& l = links_[std::size_t(i)];
  if (l.shape == LinkShape::Dh) {
    axis = ws.frames[std::size_t(i)].R.col(2);
    point = ws.frames[std::size_t(i)].t;
  } else {
    axis = ws.frames[std::size_t(i) + 1].R * l.axis;
    point = ws.frames[std::size_t(i) + 1].t;
  }
}

int SerialChain::first_outside_limits(const double* q, double tolerance) const {
  for (int j = 0; j < dof(); ++j)
    if (!(q[j] >= lower_[j] - tolerance && q[j] <= upper_[j] + tolerance)) return j;
  return -1;
}

SerialChain origin_form(const SerialChain& chain) {
  if (chain.joint_errors())
    throw ConfigError("robot '" + chain.name() +
                      "': a chain with joint errors has no origin form (its compliance terms "
                      "belong to its own links)");
  if (chain.has_loads())
    throw ConfigError("robot '" + chain.name() +
                      "': a chain whose links carry loads has no origin form (the loads "
                      "belong to its own link frames)");
  std::vector<ChainLink> out;
  Pose tail;  // the fixed transform since the last joint's motion
  for (const ChainLink& l : chain.links()) {
    if (l.shape == LinkShape::Origin) {
      ChainLink c = l;
      c.origin = tail.compose(l.origin);
      tail = {};
      if (c.fixed) {
        tail = c.origin.compose(axis_motion(c.axis, c.offset + c.fixed_value, c.prismatic));
        continue;
      }
      out.push_back(c);
      continue;
    }
    const Pose dh_tail{Eigen::AngleAxisd(l.alpha, Eigen::Vector3d::UnitX()).toRotationMatrix(),
                       Eigen::Vector3d(l.a, 0, 0) + Eigen::Vector3d(0, 0, l.d)};
    if (l.fixed) {
      const Pose rz{
          Eigen::AngleAxisd(l.offset + l.fixed_value, Eigen::Vector3d::UnitZ()).toRotationMatrix(),
          Eigen::Vector3d::Zero()};
      tail = tail.compose(rz).compose(dh_tail);
      continue;
    }
    ChainLink c = joint_link(tail, Eigen::Vector3d::UnitZ(), l.min, l.max);
    c.offset = l.offset;
    out.push_back(c);
    tail = dh_tail;
  }
  out.push_back(fixed_link(tail));
  return SerialChain(std::move(out), chain.base(), chain.name()).with_gravity(chain.gravity());
}

}  // namespace alcal
