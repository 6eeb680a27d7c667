#include "alcal/kinematics/dh_identification.hpp"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

#include "alcal/core/error.hpp"

namespace alcal {

std::vector<DhParameter> identified_parameters(const DhChain& chain,
                                               const IdentificationOptions& o) {
  std::vector<DhParameter> p;
  for (int i = 0; i < chain.num_links(); ++i) {
    const DhLink& l = chain.links()[std::size_t(i)];
    if (l.shape == LinkShape::Origin) {
      if (!l.fixed) p.push_back({i, 3});
      for (int k = kOriginTranslationX; k < kOriginRotationX + 3; ++k) p.push_back({i, k});
    } else if (!l.fixed || o.include_fixed_links) {
      for (int k = 0; k < 4; ++k) p.push_back({i, k});
    }
  }
  if (const JointErrors* e = chain.joint_errors())
    for (std::size_t t = 0; t < e->terms.size(); ++t) p.push_back({-1, kJointError, int(t)});
  return p;
}

namespace {

// The regressors of the chain's joint error terms at q (empty without joint errors or
// when no parameter is one).
Eigen::VectorXd joint_error_regressors_at(const DhChain& chain, const double* q,
                                          const std::vector<DhParameter>& params) {
  const JointErrors* e = chain.joint_errors();
  bool wanted = false;
  for (const DhParameter& p : params) wanted |= p.kind == kJointError;
  if (!e || !wanted) return {};
  FkWorkspace geometric(chain);
  chain.geometric_frames(q, geometric);
  Eigen::VectorXd r(e->values.size());
  joint_error_regressors(chain, *e, q, geometric, r);
  return r;
}

// The column of a joint error term: its regressor times the column of its joint's offset.
template <class Column>
void joint_error_column(const DhChain& chain, const DhParameter& p, const Eigen::VectorXd& r,
                        Column&& offset_column, Eigen::Ref<Eigen::VectorXd> J) {
  const JointErrorTerm& t = chain.joint_errors()->terms[std::size_t(p.term)];
  J = r[p.term] * offset_column(DhParameter{chain.active_link(t.joint), 3});
}

}  // namespace

Eigen::MatrixXd pose_jacobian(const DhChain& chain, const double* q,
                              const std::vector<DhParameter>& params) {
  FkWorkspace ws(chain);
  chain.forward_frames(q, ws);
  const Eigen::Vector3d p_end = ws.frames.back().t;
  auto column = [&](const DhParameter& p) {
    Eigen::Matrix<double, 6, 1> J = Eigen::Matrix<double, 6, 1>::Zero();
    const int i = p.link;
    const DhLink& l = chain.links()[std::size_t(i)];
    if (l.shape == LinkShape::Origin) {
      // The joint frame before the motion; the origin's parameters act in it.
      const Pose A = ws.frames[std::size_t(i)].compose(l.origin);
      const int kind = p.kind;
      const Eigen::Vector3d w = kind == 3
                                    ? Eigen::Vector3d(A.R * l.axis)
                                    : Eigen::Vector3d(A.R.col((kind - kOriginTranslationX) % 3));
      if ((kind == 3 && l.prismatic) || (kind >= kOriginTranslationX && kind < kOriginRotationX))
        J.head<3>() = w;  // a translation along w
      else
        J << w.cross(p_end - A.t), w;  // a rotation about w through A's origin
      return J;
    }
    const Pose& before = ws.frames[std::size_t(i)];     // frame i-1: z is the joint axis
    const Pose& after = ws.frames[std::size_t(i) + 1];  // frame i: x is the common normal
    const Eigen::Vector3d z = before.R.col(2), x = after.R.col(0);
    switch (p.kind) {
      case 0:
        J.head<3>() = x;
        break;  // a: along x_i
      case 1:
        J.head<3>() = z;
        break;  // d: along z_{i-1}
      case 2:   // alpha: about x_i at o_i
        J << x.cross(p_end - after.t), x;
        break;
      default:  // offset: about z_{i-1} at o_{i-1}
        J << z.cross(p_end - before.t), z;
        break;
    }
    return J;
  };
  const Eigen::VectorXd r = joint_error_regressors_at(chain, q, params);
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(6, Eigen::Index(params.size()));
  for (std::size_t c = 0; c < params.size(); ++c) {
    if (params[c].kind == kJointError)
      joint_error_column(chain, params[c], r, column, J.col(Eigen::Index(c)));
    else
      J.col(Eigen::Index(c)) = column(params[c]);
  }
  return J;
}

namespace {

// The nominal chain with the DH parameters and joint offsets moved by `total`; origin
// parameters are a local change, so they compose onto the current chain's origins with
// `step` (total = the sum of the accepted steps + step).
DhChain with_parameters(const DhChain& base, const DhChain& current,
                        const std::vector<DhParameter>& params, const Eigen::VectorXd& total,
                        const Eigen::VectorXd& step) {
  std::vector<DhLink> links = base.links();
  std::vector<Eigen::Matrix<double, 6, 1>> origin_step(links.size(),
                                                       Eigen::Matrix<double, 6, 1>::Zero());
  std::shared_ptr<JointErrors> errors;
  if (const JointErrors* e = base.joint_errors()) errors = std::make_shared<JointErrors>(*e);
  for (std::size_t c = 0; c < params.size(); ++c) {
    if (params[c].kind == kJointError) {
      errors->values[params[c].term] += total[Eigen::Index(c)];
      continue;
    }
    DhLink& l = links[std::size_t(params[c].link)];
    if (params[c].kind >= kOriginTranslationX) {
      origin_step[std::size_t(params[c].link)][params[c].kind - kOriginTranslationX] =
          step[Eigen::Index(c)];
      continue;
    }
    double* field[4] = {&l.a, &l.d, &l.alpha, &l.offset};
    *field[params[c].kind] += total[Eigen::Index(c)];
  }
  for (std::size_t i = 0; i < links.size(); ++i) {
    if (links[i].shape != LinkShape::Origin) continue;
    const Eigen::Vector3d r = origin_step[i].tail<3>();
    Pose d;
    d.t = origin_step[i].head<3>();
    if (r.norm() > 0) d.R = Eigen::AngleAxisd(r.norm(), r / r.norm()).toRotationMatrix();
    links[i].origin = current.links()[i].origin.compose(d);
    // Keep the rotation orthonormal over many small steps.
    links[i].origin.R = Eigen::Quaterniond(links[i].origin.R).normalized().toRotationMatrix();
  }
  return DhChain(std::move(links), base.base(), base.name())
      .with_gravity(base.gravity())
      .with_joint_errors(std::move(errors));
}

}  // namespace

DhChain with_parameter_step(const DhChain& nominal, const DhChain& current,
                            const std::vector<DhParameter>& params, const Eigen::VectorXd& total,
                            const Eigen::VectorXd& step) {
  return with_parameters(nominal, current, params, total, step);
}

void point_jacobian(const DhChain& chain, const double* q, const FkWorkspace& ws,
                    const Eigen::Vector3d& point, const std::vector<DhParameter>& params,
                    Eigen::Ref<Eigen::MatrixXd> J) {
  // pose_jacobian's columns about `point`; kept apart so that pose_jacobian's rounding (and
  // every identification's output bytes) stays as it was.
  J.setZero();
  const auto column = [&](const DhParameter& p, Eigen::Ref<Eigen::VectorXd> Jc) {
    const int i = p.link;
    const DhLink& l = chain.links()[std::size_t(i)];
    const int kind = p.kind;
    Eigen::Vector3d w, at;
    bool translation;
    if (l.shape == LinkShape::Origin) {
      const Pose A = ws.frames[std::size_t(i)].compose(l.origin);
      w = kind == 3 ? Eigen::Vector3d(A.R * l.axis)
                    : Eigen::Vector3d(A.R.col((kind - kOriginTranslationX) % 3));
      at = A.t;
      translation =
          (kind == 3 && l.prismatic) || (kind >= kOriginTranslationX && kind < kOriginRotationX);
    } else {
      const Pose& before = ws.frames[std::size_t(i)];
      const Pose& after = ws.frames[std::size_t(i) + 1];
      w = kind == 0 || kind == 2 ? after.R.col(0) : before.R.col(2);
      at = kind == 2 ? after.t : before.t;
      translation = kind < 2;
    }
    Jc.setZero();
    if (translation)
      Jc.head<3>() = w;
    else
      Jc << w.cross(point - at), w;
  };
  const Eigen::VectorXd r = joint_error_regressors_at(chain, q, params);
  Eigen::Matrix<double, 6, 1> offset;
  for (std::size_t c = 0; c < params.size(); ++c) {
    if (params[c].kind != kJointError) {
      column(params[c], J.col(Eigen::Index(c)));
      continue;
    }
    // A deflection of the term's joint: its regressor times the joint offset's column.
    const JointErrorTerm& t = chain.joint_errors()->terms[std::size_t(params[c].term)];
    column(DhParameter{chain.active_link(t.joint), 3}, offset);
    J.col(Eigen::Index(c)) = r[params[c].term] * offset;
  }
}

namespace {

// Rotation vector of R (log map), accurate for small angles.
Eigen::Vector3d rotation_log(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

// Weighted residuals (6N) of `chain` against the measurements.
Eigen::VectorXd residuals(const DhChain& chain, const Eigen::MatrixXd& Q, const Eigen::MatrixXd& Y,
                          const IdentificationOptions& o) {
  Eigen::VectorXd r(6 * Q.cols());
  for (Eigen::Index n = 0; n < Q.cols(); ++n) {
    const Pose T = chain.forward(Q.col(n).data());
    const Eigen::Matrix3d Rm = rotation_from_quaternion(Y.col(n).tail<4>());
    r.segment<3>(6 * n) = o.position_weight * (Y.col(n).head<3>() - T.t);
    r.segment<3>(6 * n + 3) = o.orientation_weight * rotation_log(Rm * T.R.transpose());
  }
  return r;
}

// `chain` with the standard deviations of its joint error values: the residual variance
// (data rows `r`) times the pseudo-inverse of JᵀJ over the directions J keeps.
DhChain with_joint_error_std(const DhChain& chain, const std::vector<DhParameter>& params,
                             const Eigen::MatrixXd& J, const Eigen::VectorXd& r) {
  const JointErrors* e = chain.joint_errors();
  if (!e || J.cols() == 0) return chain;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeThinV);
  const Eigen::VectorXd& s = svd.singularValues();
  Eigen::Index rank = 0;
  while (rank < s.size() && s[rank] > 1e-9 * s[0]) ++rank;
  const double variance = r.squaredNorm() / double(std::max<Eigen::Index>(1, r.size() - rank));
  auto out = std::make_shared<JointErrors>(*e);
  out->std = Eigen::VectorXd::Zero(e->values.size());
  for (std::size_t c = 0; c < params.size(); ++c)
    if (params[c].kind == kJointError)
      out->std[params[c].term] =
          std::sqrt(variance * (svd.matrixV().row(Eigen::Index(c)).head(rank).array() /
                                s.head(rank).transpose().array())
                                   .square()
                                   .sum());
  return chain.with_joint_errors(std::move(out));
}

// (column, 1/σ) of every joint error term of `params` with a prior: σ the value that
// deflects its joint by `prior_deg`, rms of its regressor over the columns of Q. None for
// prior_deg 0, for a term whose regressor vanishes there (it has no column to hold), and
// for the joints form's compliances (one a joint, and deflections of degrees are real).
std::vector<std::pair<Eigen::Index, double>> joint_error_priors(
    const DhChain& chain, const Eigen::MatrixXd& Q, const std::vector<DhParameter>& params,
    double prior_deg) {
  std::vector<std::pair<Eigen::Index, double>> out;
  const JointErrors* e = chain.joint_errors();
  if (!(prior_deg > 0) || !e || e->terms.empty()) return out;
  const Eigen::VectorXd rms = joint_error_regressor_rms(chain, Q);
  const double sigma_rad = prior_deg * 3.14159265358979323846 / 180;
  for (std::size_t c = 0; c < params.size(); ++c)
    if (params[c].kind == kJointError && rms[params[c].term] > 0 &&
        !e->terms[std::size_t(params[c].term)].joint_compliance())
      out.push_back({Eigen::Index(c), rms[params[c].term] / sigma_rad});
  return out;
}

}  // namespace

std::string parameter_name(const DhChain& chain, const DhParameter& p,
                           const std::vector<std::string>& link_names) {
  if (p.kind == kJointError) {
    if (!chain.joint_errors() || p.term < 0 ||
        std::size_t(p.term) >= chain.joint_errors()->terms.size())
      throw ConfigError("parameter_name: the chain has no joint error term " +
                        std::to_string(p.term));
    return term_name(chain.joint_errors()->terms[std::size_t(p.term)]);
  }
  static const char* const dh_kind[] = {"a", "d", "alpha", "theta"};
  static const char* const origin_kind[] = {"origin.tx", "origin.ty", "origin.tz",
                                            "origin.rx", "origin.ry", "origin.rz"};
  if (p.kind < 0 || p.kind >= kJointError)
    throw ConfigError("parameter_name: unknown parameter kind " + std::to_string(p.kind));
  const std::string link =
      std::size_t(p.link) < link_names.size() && !link_names[std::size_t(p.link)].empty()
          ? link_names[std::size_t(p.link)]
          : "link" + std::to_string(p.link);
  return link + "." + (p.kind < 4 ? dh_kind[p.kind] : origin_kind[p.kind - kOriginTranslationX]);
}

namespace {

// The rank and the unidentifiable directions of `J` (weighted, unscaled) at the solution,
// into `out`; `name(c)` names column c.
template <class Name>
void report_observability(const Eigen::MatrixXd& J, double cutoff, const Name& name,
                          IdentificationResult& out) {
  const Eigen::Index P = J.cols();
  // At the solution, in the column-scaled Jacobian (units out of the way: what is left
  // is collinearity, as in the sensor-cell report). A column that vanishes next to the
  // largest (a joint parallel to gravity carries no torque) is a direction by itself:
  // scaled, its rounding noise would look like information.
  const Eigen::VectorXd norm = J.colwise().norm().transpose();
  const double floor = cutoff * norm.maxCoeff();
  std::vector<Eigen::Index> kept;
  for (Eigen::Index c = 0; c < P; ++c) {
    if (norm[c] > floor)
      kept.push_back(c);
    else
      out.unidentifiable.push_back({{name(c), 1.0}});
  }
  const auto K = Eigen::Index(kept.size());
  Eigen::MatrixXd Js = Eigen::MatrixXd::Zero(std::max(J.rows(), K), K);
  for (Eigen::Index k = 0; k < K; ++k)
    Js.col(k).head(J.rows()) = J.col(kept[std::size_t(k)]) / norm[kept[std::size_t(k)]];
  out.rank = 0;
  if (K > 0) {
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(Js, Eigen::ComputeFullV);
    const Eigen::VectorXd& s = svd.singularValues();
    while (out.rank < K && s[out.rank] > cutoff * s[0]) ++out.rank;
    // The null space's basis from the SVD is arbitrary where it has several dimensions
    // (rounding of the inputs turns it); its reduced row echelon form is not: one
    // direction per parameter that the ones before it (in parameter order) do not fix.
    Eigen::MatrixXd N = svd.matrixV().rightCols(K - out.rank).transpose();
    Eigen::Index row = 0;
    for (Eigen::Index c = 0; c < K && row < N.rows(); ++c) {
      Eigen::Index best = row;
      N.col(c).segment(row, N.rows() - row).cwiseAbs().maxCoeff(&best);
      best += row;
      // Relative to what is left: a pivot from rounding noise would blow the row up.
      const double left = N.bottomRows(N.rows() - row).cwiseAbs().maxCoeff();
      if (std::abs(N(best, c)) <= 1e-8 * left) continue;
      N.row(row).swap(N.row(best));
      N.row(row) /= N(row, c);
      for (Eigen::Index r2 = 0; r2 < N.rows(); ++r2)
        if (r2 != row) N.row(r2) -= N(r2, c) * N.row(row);
      ++row;
    }
    for (Eigen::Index k = 0; k < N.rows(); ++k) {
      const Eigen::VectorXd v = N.row(k).transpose().normalized();
      std::vector<std::pair<std::string, double>> direction;
      for (Eigen::Index c = 0; c < K; ++c)
        if (std::abs(v[c]) >= 0.1) direction.push_back({name(kept[std::size_t(c)]), v[c]});
      std::stable_sort(direction.begin(), direction.end(), [](const auto& a, const auto& b) {
        return std::abs(a.second) > std::abs(b.second);
      });
      out.unidentifiable.push_back(std::move(direction));
    }
  }
}

}  // namespace

IdentificationResult identify_dh(const DhChain& nominal, const Eigen::MatrixXd& Q,
                                 const Eigen::MatrixXd& Y, const IdentificationOptions& o) {
  if (Q.rows() != nominal.dof() || Y.rows() != 7 || Y.cols() != Q.cols() || Q.cols() == 0)
    throw ConfigError("identify_dh: expected configurations (" + std::to_string(nominal.dof()) +
                      " x N) and poses (7 x N) of equal N > 0");
  check_asked_joint_errors(nominal, o.joint_errors);
  // With joint errors to identify, they start at zero beside the nominal geometry.
  const DhChain start = o.joint_errors.any() && !nominal.joint_errors()
                            ? nominal.with_joint_errors(std::make_shared<JointErrors>(
                                  zero_joint_errors(nominal, o.joint_errors)))
                            : nominal;
  const auto params = identified_parameters(start, o);
  const Eigen::Index P = Eigen::Index(params.size());
  Eigen::VectorXd total = Eigen::VectorXd::Zero(P);
  DhChain current = start;
  // The joint error terms' prior rows, after the poses' (weight 1/σ a column).
  const std::vector<std::pair<Eigen::Index, double>> priors =
      joint_error_priors(start, Q, params, o.joint_error_prior_deg);
  const auto all_residuals = [&](const DhChain& chain, const Eigen::VectorXd& at) {
    Eigen::VectorXd r(6 * Q.cols() + Eigen::Index(priors.size()));
    r.head(6 * Q.cols()) = residuals(chain, Q, Y, o);
    for (std::size_t k = 0; k < priors.size(); ++k)
      r[6 * Q.cols() + Eigen::Index(k)] = -priors[k].second * at[priors[k].first];
    return r;
  };
  Eigen::VectorXd r = all_residuals(current, total);
  double lambda = 1e-6;
  IdentificationResult out{current};
  out.parameters = int(P);
  const auto weighted_jacobian = [&](const DhChain& chain) {
    Eigen::MatrixXd J(6 * Q.cols(), P);
    for (Eigen::Index n = 0; n < Q.cols(); ++n) {
      const Eigen::MatrixXd Jn = pose_jacobian(chain, Q.col(n).data(), params);
      J.middleRows(6 * n, 3) = o.position_weight * Jn.topRows(3);
      J.middleRows(6 * n + 3, 3) = o.orientation_weight * Jn.bottomRows(3);
    }
    return J;
  };
  const auto jacobian_with_priors = [&](const DhChain& chain) {
    if (priors.empty()) return weighted_jacobian(chain);
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(6 * Q.cols() + Eigen::Index(priors.size()), P);
    J.topRows(6 * Q.cols()) = weighted_jacobian(chain);
    for (std::size_t k = 0; k < priors.size(); ++k)
      J(6 * Q.cols() + Eigen::Index(k), priors[k].first) = priors[k].second;
    return J;
  };
  for (int it = 0; it < o.max_iterations; ++it) {
    const Eigen::MatrixXd J = jacobian_with_priors(current);
    // Truncated-SVD Levenberg–Marquardt step: damp the kept directions, drop the
    // unidentifiable ones (their corrections stay at zero).
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeThinU | Eigen::ComputeThinV);
    const Eigen::VectorXd& s = svd.singularValues();
    const double cutoff = o.singular_cutoff * (s.size() ? s[0] : 0.0);
    int rank = 0;
    Eigen::VectorXd ut_r = svd.matrixU().transpose() * r;
    Eigen::VectorXd coef = Eigen::VectorXd::Zero(s.size());
    for (Eigen::Index k = 0; k < s.size(); ++k)
      if (s[k] > cutoff) {
        ++rank;
        coef[k] = s[k] / (s[k] * s[k] + lambda) * ut_r[k];
      }
    out.rank = rank;
    const Eigen::VectorXd step = svd.matrixV() * coef;
    const DhChain trial = with_parameters(start, current, params, total + step, step);
    const Eigen::VectorXd r_trial = all_residuals(trial, total + step);
    out.iterations = it + 1;
    if (r_trial.squaredNorm() <= r.squaredNorm()) {
      total += step;
      current = trial;
      r = r_trial;
      lambda = std::max(lambda / 10, 1e-15);
      if (step.norm() < o.tolerance) break;
    } else {
      lambda *= 10;
      if (lambda > 1e10) break;
    }
  }
  out.chain =
      with_joint_error_std(current, params, jacobian_with_priors(current), r.head(6 * Q.cols()));
  if (P > 0)
    report_observability(
        weighted_jacobian(current), o.singular_cutoff,
        [&](Eigen::Index c) { return parameter_name(current, params[std::size_t(c)]); }, out);
  double sp = 0, so = 0;
  for (Eigen::Index n = 0; n < Q.cols(); ++n) {
    sp += r.segment<3>(6 * n).squaredNorm();
    so += r.segment<3>(6 * n + 3).squaredNorm();
  }
  out.rms_position_mm = std::sqrt(sp / double(Q.cols())) / o.position_weight;
  out.rms_orientation_rad = std::sqrt(so / double(Q.cols())) / o.orientation_weight;
  return out;
}

}  // namespace alcal
