#include "alcal/measure/cell_identification.hpp"

#include <Eigen/Geometry>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

#include "alcal/core/error.hpp"
#include "alcal/core/units.hpp"
#include "median.hpp"

namespace alcal {

void CellIdentificationOptions::validate() const {
  if (!(reject_sigma == 0 || reject_sigma >= 1))
    throw FieldError("reject_sigma", " = " + std::to_string(reject_sigma) + "; must be 0 or >= 1");
  if (max_iterations < 1) throw FieldError("max_iterations", " must be >= 1");
  if (!(singular_cutoff > 0 && singular_cutoff < 1))
    throw FieldError("singular_cutoff", " must be in (0, 1)");
  if (!(still_joint_deg >= 0)) throw FieldError("still_joint_deg", " must be >= 0");
  joint_errors.validate();
  if (!(joint_error_prior_deg >= 0))
    throw FieldError("joint_error_prior_deg", " must be >= 0 (0: no prior)");
}

namespace {

// Median of the norm of a 3-D standard normal vector: turns a median distance into a
// per-axis standard deviation.
constexpr double kChi3Median = 1.5381722;
const std::string kNotConverged =
    "Levenberg-Marquardt stopped at its iteration limit before converging: the result may be "
    "off; check the units, the joint order and the robot file";

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}
Eigen::Matrix3d exp_so3(const Eigen::Vector3d& r) {
  const double a = r.norm();
  return a > 0 ? Eigen::AngleAxisd(a, r / a).toRotationMatrix() : Eigen::Matrix3d::Identity();
}
Eigen::Vector3d log_so3(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

// A cell block among the unknowns: a station or a target, its first column and size.
struct CellBlock {
  bool station;
  std::size_t index;  // into cell.stations or cell.targets
  Eigen::Index column;
  int size;  // 6 for a station or a pose target, 3 for a point target
};

// The problem: which parameters move, where their columns are, the rows in use and their
// whitening. Parameters: the free kinematic ones, then the cell blocks.
struct Problem {
  Problem(const SerialChain& n, const MeasurementSet& set, const SensorCell& given)
      : nominal(n), m(set), start(given) {}
  const SerialChain& nominal;
  const MeasurementSet& m;
  const SensorCell& start;  // the priors' values
  // The kinematic parameters the chain is built from (totals from nominal, origins in
  // global coordinates: nominal·(Exp(r), t)), and which of them are estimated.
  std::vector<DhParameter> all;
  std::vector<std::size_t> free;
  std::vector<CellBlock> blocks;
  Eigen::Index columns = 0;
  std::vector<Eigen::Index> rows;                          // measurement rows in use
  Eigen::VectorXd position_sigma, rotation_sigma, robust;  // per row of m [mm], [rad], weight
  // Where a station has a beam noise model: per row of m, Σ^(-1/2) of its position in the
  // station's frame (position_sigma is then its isotropic equivalent); empty: none has.
  std::vector<Eigen::Matrix3d> beam_whitening;
  Eigen::Index prior_rows = 0;
  // Joint error terms with a prior at zero: (free column, σ), one row each after the
  // cell's priors.
  std::vector<std::pair<Eigen::Index, double>> joint_priors;

  Eigen::Index residual_size() const {
    return Eigen::Index(rows.size()) * residual_rows(m.kind) + prior_rows;
  }
};

struct State {
  SerialChain chain;
  Eigen::VectorXd total;  // of every parameter in Problem::all, from nominal
  SensorCell cell;
};

// SO(3)'s right Jacobian: Exp(r + δ) ≈ Exp(r)·Exp(J_r(r)·δ).
Eigen::Matrix3d right_jacobian(const Eigen::Vector3d& r) {
  const double a = r.norm();
  const Eigen::Matrix3d S = skew(r);
  if (a < 1e-8) return Eigen::Matrix3d::Identity() - 0.5 * S;
  return Eigen::Matrix3d::Identity() - (1 - std::cos(a)) / (a * a) * S +
         (a - std::sin(a)) / (a * a * a) * S * S;
}

// The chain at `total`: DH parameters and joint offsets added to nominal, each origin
// nominal·(Exp(r), t). Global coordinates keep a held parameter exactly at nominal (local
// steps composed one after another would not: their rotations do not commute).
SerialChain chain_at(const SerialChain& nominal, const std::vector<DhParameter>& all,
                     const Eigen::VectorXd& total) {
  std::vector<ChainLink> links = nominal.links();
  std::vector<Eigen::Matrix<double, 6, 1>> origin(links.size(),
                                                  Eigen::Matrix<double, 6, 1>::Zero());
  std::shared_ptr<JointErrors> errors;
  if (const JointErrors* e = nominal.joint_errors()) errors = std::make_shared<JointErrors>(*e);
  for (std::size_t c = 0; c < all.size(); ++c) {
    if (all[c].kind == kJointError) {
      errors->values[all[c].term] += total[Eigen::Index(c)];
      continue;
    }
    ChainLink& l = links[std::size_t(all[c].link)];
    if (all[c].kind >= kOriginTranslationX) {
      origin[std::size_t(all[c].link)][all[c].kind - kOriginTranslationX] = total[Eigen::Index(c)];
      continue;
    }
    double* field[4] = {&l.a, &l.d, &l.alpha, &l.offset};
    *field[all[c].kind] += total[Eigen::Index(c)];
  }
  for (std::size_t i = 0; i < links.size(); ++i) {
    if (links[i].shape != LinkShape::Origin || origin[i].isZero()) continue;
    Pose d;
    d.R = exp_so3(origin[i].tail<3>());
    d.t = origin[i].head<3>();
    links[i].origin = nominal.links()[i].origin.compose(d);
  }
  return SerialChain(std::move(links), nominal.base(), nominal.name())
      .with_gravity(nominal.gravity())
      .with_joint_errors(std::move(errors));
}

// Per parameter of Problem::all, the columns of the local Jacobian (point_jacobian's:
// a change composed onto the current origin) that make its global column.
struct GlobalColumns {
  std::vector<std::vector<std::pair<Eigen::Index, double>>> mix;
};
GlobalColumns global_columns(const std::vector<DhParameter>& all, const Eigen::VectorXd& total) {
  GlobalColumns g;
  g.mix.resize(all.size());
  for (std::size_t c = 0; c < all.size(); ++c) g.mix[c] = {{Eigen::Index(c), 1.0}};
  // Each origin link's six columns, when all six are there.
  for (std::size_t c = 0; c + 5 < all.size(); ++c) {
    if (all[c].kind != kOriginTranslationX) continue;
    bool whole = true;
    for (int k = 0; k < 6; ++k)
      whole &= all[c + std::size_t(k)].link == all[c].link &&
               all[c + std::size_t(k)].kind == kOriginTranslationX + k;
    if (!whole) continue;
    const Eigen::Vector3d r = total.segment<3>(Eigen::Index(c) + 3);
    const Eigen::Matrix3d Rt = exp_so3(r).transpose(), Jr = right_jacobian(r);
    for (int k = 0; k < 3; ++k) {
      g.mix[c + std::size_t(k)].clear();
      g.mix[c + 3 + std::size_t(k)].clear();
      for (int j = 0; j < 3; ++j) {
        g.mix[c + std::size_t(k)].push_back({Eigen::Index(c) + j, Rt(j, k)});
        g.mix[c + 3 + std::size_t(k)].push_back({Eigen::Index(c) + 3 + j, Jr(j, k)});
      }
    }
  }
  return g;
}

// Residuals (whitened) and, when J is given, their Jacobian at `s`.
Eigen::VectorXd evaluate(const Problem& p, const State& s, Eigen::MatrixXd* J) {
  const int k = residual_rows(p.m.kind);
  const Eigen::Index K = Eigen::Index(p.free.size());
  Eigen::VectorXd e(p.residual_size());
  if (J) J->setZero(p.residual_size(), p.columns);
  FkWorkspace ws(s.chain);
  Eigen::MatrixXd Jall(6, Eigen::Index(p.all.size())), Jk(6, K);
  const GlobalColumns global = J ? global_columns(p.all, s.total) : GlobalColumns{};
  // Column of each station's and target's block (-1: not estimated).
  std::vector<Eigen::Index> station_col(s.cell.stations.size(), -1),
      target_col(s.cell.targets.size(), -1);
  for (const CellBlock& b : p.blocks) (b.station ? station_col : target_col)[b.index] = b.column;
  for (std::size_t n = 0; n < p.rows.size(); ++n) {
    const Eigen::Index r = p.rows[n], row = Eigen::Index(n) * k;
    s.chain.forward_frames(p.m.Q.col(r).data(), ws);
    const std::size_t ti = std::size_t(
        std::find_if(s.cell.targets.begin(), s.cell.targets.end(),
                     [&](const Target& t) { return t.id == p.m.target[std::size_t(r)]; }) -
        s.cell.targets.begin());
    const std::size_t si =
        std::size_t(std::find_if(s.cell.stations.begin(), s.cell.stations.end(),
                                 [&](const SensorStation& st) {
                                   return st.station == p.m.station[std::size_t(r)];
                                 }) -
                    s.cell.stations.begin());
    const Target& t = s.cell.targets[ti];
    const Pose pred = predicted_in_base(t, ws.frames.back());
    const Pose meas = measured_in_base(s.cell, p.m, r);
    // The position rows' whitening, applied to base-frame differences.
    const Eigen::Matrix3d wp =
        p.beam_whitening.empty()
            ? Eigen::Matrix3d(Eigen::Matrix3d::Identity() *
                              (std::sqrt(p.robust[r]) / p.position_sigma[r]))
            : Eigen::Matrix3d(std::sqrt(p.robust[r]) * p.beam_whitening[std::size_t(r)] *
                              s.cell.stations[si].base_from_sensor.R.transpose());
    const double wr =
        p.m.kind == TargetKind::Pose ? std::sqrt(p.robust[r]) / p.rotation_sigma[r] : 0;
    e.segment<3>(row) = wp * (pred.t - meas.t);
    if (k == 6) e.segment<3>(row + 3) = wr * log_so3(pred.R * meas.R.transpose());
    if (!J) continue;
    if (K > 0 && t.link == TargetLink::Tip) {
      point_jacobian(s.chain, p.m.Q.col(r).data(), ws, pred.t, p.all, Jall);
      for (Eigen::Index f = 0; f < K; ++f) {
        Jk.col(f).setZero();
        for (const auto& [col, w] : global.mix[p.free[std::size_t(f)]])
          Jk.col(f) += w * Jall.col(col);
      }
      J->block(row, 0, 3, K) = wp * Jk.topRows(3);
      if (k == 6) J->block(row + 3, 0, 3, K) = wr * Jk.bottomRows(3);
    }
    if (const Eigen::Index c = station_col[si]; c >= 0) {
      J->block<3, 3>(row, c) = -wp;
      J->block<3, 3>(row, c + 3) = wp * skew(meas.t);
      if (k == 6) J->block<3, 3>(row + 3, c + 3) = -wr * Eigen::Matrix3d::Identity();
    }
    if (const Eigen::Index c = target_col[ti]; c >= 0) {
      const Eigen::Matrix3d R_link =
          t.link == TargetLink::Base ? Eigen::Matrix3d::Identity() : ws.frames.back().R;
      J->block<3, 3>(row, c) = wp * R_link;
      if (k == 6) J->block<3, 3>(row + 3, c + 3) = wr * pred.R;
    }
  }
  // Priors: each prior block's deviation from its given value over its σ.
  Eigen::Index row = Eigen::Index(p.rows.size()) * k;
  for (const CellBlock& b : p.blocks) {
    const bool station = b.station;
    const SensorStation* st = station ? &s.cell.stations[b.index] : nullptr;
    const Target* tg = station ? nullptr : &s.cell.targets[b.index];
    const BlockState state = station ? st->state : tg->state;
    if (state != BlockState::Prior) continue;
    const double sm = station ? st->sigma_mm : tg->sigma_mm;
    const double sr = (station ? st->sigma_deg : tg->sigma_deg) * kDeg;
    const Pose now = station ? st->base_from_sensor : tg->offset;
    const Pose given =
        station ? p.start.station(st->station)->base_from_sensor : p.start.target(tg->id)->offset;
    e.segment<3>(row) = (now.t - given.t) / sm;
    if (J) {
      J->block<3, 3>(row, b.column) = Eigen::Matrix3d::Identity() / sm;
      if (station) J->block<3, 3>(row, b.column + 3) = -skew(now.t) / sm;
    }
    row += 3;
    if (b.size == 6) {
      e.segment<3>(row) = log_so3(now.R * given.R.transpose()) / sr;
      if (J)
        J->block<3, 3>(row, b.column + 3) =
            (station ? Eigen::Matrix3d::Identity() : Eigen::Matrix3d(now.R)) / sr;
      row += 3;
    }
  }
  for (const auto& [column, sigma] : p.joint_priors) {
    e[row] = s.total[Eigen::Index(p.free[std::size_t(column)])] / sigma;
    if (J) (*J)(row, column) = 1 / sigma;
    ++row;
  }
  return e;
}

State apply_step(const Problem& p, const State& s, const Eigen::VectorXd& step) {
  const Eigen::Index K = Eigen::Index(p.free.size());
  State out{s.chain, s.total, s.cell};
  if (K > 0) {
    for (Eigen::Index f = 0; f < K; ++f) out.total[Eigen::Index(p.free[std::size_t(f)])] += step[f];
    out.chain = chain_at(p.nominal, p.all, out.total);
  }
  for (const CellBlock& b : p.blocks) {
    const Eigen::Vector3d dt = step.segment<3>(b.column);
    if (b.station) {
      Pose& T = out.cell.stations[b.index].base_from_sensor;
      const Eigen::Matrix3d dR = exp_so3(step.segment<3>(b.column + 3));
      T.R = Eigen::Quaterniond(dR * T.R).normalized().toRotationMatrix();
      T.t = dR * T.t + dt;
    } else {
      Pose& o = out.cell.targets[b.index].offset;
      o.t += dt;
      if (b.size == 6)
        o.R = Eigen::Quaterniond(o.R * exp_so3(step.segment<3>(b.column + 3)))
                  .normalized()
                  .toRotationMatrix();
    }
  }
  return out;
}

// The column-scaled, truncated SVD of J: J·D⁻¹ = Q·R, R = U·S·Vᵀ.
struct Decomposition {
  Eigen::VectorXd scale;  // D
  Eigen::MatrixXd U, V;
  Eigen::VectorXd s;
  Eigen::HouseholderQR<Eigen::MatrixXd> qr;
  int rank = 0;
};

Decomposition decompose(const Eigen::MatrixXd& J, double cutoff) {
  Decomposition d;
  const Eigen::Index P = J.cols();
  d.scale = J.colwise().norm().transpose();
  // A column that rounding alone keeps from zero (a joint error term whose regressor
  // vanishes, e.g. a link's moment along its own joint's axis) is zeroed, and so
  // truncated, instead of growing into a direction of its own.
  const double tiny = 1e-12 * (P > 0 ? d.scale.maxCoeff() : 0.0);
  std::vector<Eigen::Index> zero;
  for (Eigen::Index c = 0; c < P; ++c)
    if (!(d.scale[c] > tiny)) d.scale[c] = 1, zero.push_back(c);
  Eigen::MatrixXd Js = J * d.scale.cwiseInverse().asDiagonal();
  for (Eigen::Index c : zero) Js.col(c).setZero();
  if (Js.rows() < P) Js.conservativeResize(P, P), Js.bottomRows(P - J.rows()).setZero();
  d.qr.compute(Js);
  const Eigen::MatrixXd R = d.qr.matrixQR().topRows(P).triangularView<Eigen::Upper>();
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  d.U = svd.matrixU();
  d.V = svd.matrixV();
  d.s = svd.singularValues();
  for (Eigen::Index k = 0; k < d.s.size(); ++k)
    if (d.s[k] > cutoff * d.s[0]) ++d.rank;
  return d;
}

// The damped step for residual e (scaled back to parameter units).
Eigen::VectorXd lm_step(const Decomposition& d, const Eigen::VectorXd& e, double lambda) {
  const Eigen::Index P = d.V.rows();
  Eigen::VectorXd qe = e;
  if (qe.size() < P) qe.conservativeResize(P), qe.tail(P - e.size()).setZero();
  qe = d.qr.householderQ().transpose() * qe;
  const Eigen::VectorXd ut = d.U.transpose() * qe.head(P);
  Eigen::VectorXd coef = Eigen::VectorXd::Zero(P);
  for (int k = 0; k < d.rank; ++k) coef[k] = -d.s[k] / (d.s[k] * d.s[k] + lambda) * ut[k];
  return (d.V * coef).cwiseQuotient(d.scale);
}

// Levenberg–Marquardt at fixed weights; returns the iterations taken.
int solve(const Problem& p, State& s, const CellIdentificationOptions& o) {
  if (p.columns == 0) return 0;
  Eigen::MatrixXd J;
  Eigen::VectorXd e = evaluate(p, s, &J);
  double cost = e.squaredNorm(), lambda = 1e-6;
  int it = 0;
  while (it < o.max_iterations) {
    const Decomposition d = decompose(J, o.singular_cutoff);
    bool accepted = false;
    while (it < o.max_iterations && !accepted) {
      ++it;
      const Eigen::VectorXd step = lm_step(d, e, lambda);
      State trial = apply_step(p, s, step);
      const Eigen::VectorXd e_trial = evaluate(p, trial, nullptr);
      const double c_trial = e_trial.squaredNorm();
      if (std::isfinite(c_trial) && c_trial <= cost) {
        const double scaled = step.cwiseProduct(d.scale).norm();
        const double gain = cost - c_trial;
        s = std::move(trial);
        e = evaluate(p, s, &J);
        cost = e.squaredNorm();
        lambda = std::max(lambda / 10, 1e-15);
        accepted = true;
        if (scaled < 1e-12 || gain <= 1e-12 * cost) return it;
      } else {
        lambda *= 10;
        if (lambda > 1e12) return it;
      }
    }
  }
  return it;
}

// The registered cell refined by LM on the nominal arm (robust weights: a few gross rows
// cannot pull it), which the closed-form alternation only approaches when the offsets are
// long; the registration's median is then the nominal arm's.
void refine_cell(const Problem& p, State& s, const CellIdentificationOptions& o,
                 Registration& reg) {
  Problem c(p.nominal, p.m, p.start);
  c.all = p.all;
  const Eigen::Index K = Eigen::Index(p.free.size());
  for (CellBlock b : p.blocks) {
    b.column -= K;
    c.blocks.push_back(b);
  }
  c.columns = p.columns - K;
  if (c.columns == 0) return;
  const Eigen::Index M = p.m.size();
  for (Eigen::Index r = 0; r < M; ++r) c.rows.push_back(r);
  c.position_sigma = Eigen::VectorXd::Ones(M);
  c.rotation_sigma = Eigen::VectorXd::Constant(M, 0.01);
  const auto distances = [&] {
    std::vector<double> d;
    FkWorkspace ws(s.chain);
    for (Eigen::Index r = 0; r < M; ++r) {
      s.chain.forward_frames(p.m.Q.col(r).data(), ws);
      d.push_back(
          (predicted_in_base(*s.cell.target(p.m.target[std::size_t(r)]), ws.frames.back()).t -
           measured_in_base(s.cell, p.m, r).t)
              .norm());
    }
    return d;
  };
  for (int round = 0; round < 3; ++round) {
    const std::vector<double> d = distances();
    const double scale = 3 * std::max(median(d), 1e-9);
    c.robust.resize(M);
    for (Eigen::Index r = 0; r < M; ++r)
      c.robust[r] = 1 / (1 + (d[std::size_t(r)] / scale) * (d[std::size_t(r)] / scale));
    solve(c, s, o);
  }
  reg.median_mm = median(distances());
  reg.cell = s.cell;
}

// identify_with_cell with the cell's gravity already in the chain; warm_fit: the fit
// without joint errors to start from (null: made here when needed).
CellIdentificationResult identify_in_base_gravity(const SerialChain& given_nominal,
                                                  const MeasurementSet& measured,
                                                  const SensorCell& given,
                                                  const CellIdentificationOptions& o,
                                                  const CellIdentificationResult* warm_fit) {
  o.validate();
  check_asked_joint_errors(given_nominal, o.joint_errors);
  // Joint errors asked for start at zero; a chain's own start from their values.
  const SerialChain nominal = o.joint_errors.any() && !given_nominal.joint_errors()
                                  ? given_nominal.with_joint_errors(std::make_shared<JointErrors>(
                                        zero_joint_errors(given_nominal, o.joint_errors)))
                                  : given_nominal;
  MeasurementSet m = measured;
  std::vector<std::string> out_warnings_early;
  if (m.size() == 0) throw ConfigError(m.source + ": no measurements");
  if (m.dof() != nominal.dof())
    throw ConfigError(m.source + ": " + std::to_string(m.dof()) + " joint columns, the robot has " +
                      std::to_string(nominal.dof()) + " joints");
  const SensorCell start = complete_cell(given, m, "the cell");
  for (const Target& t : start.targets)
    if (std::find(m.target.begin(), m.target.end(), t.id) == m.target.end())
      out_warnings_early.push_back("target " + std::to_string(t.id) + " of the cell is not in " +
                                   m.source + ": it is left as given");
  for (const auto& s : start.stations)
    if (s.state == BlockState::Prior && !(s.sigma_mm > 0 && s.sigma_deg > 0))
      throw ConfigError("station " + std::to_string(s.station) +
                        ": a prior needs sigma_mm > 0 and sigma_deg > 0");
  for (const auto& t : start.targets)
    if (t.state == BlockState::Prior &&
        !(t.sigma_mm > 0 && (t.kind == TargetKind::Point || t.sigma_deg > 0)))
      throw ConfigError("target " + std::to_string(t.id) + ": a prior needs sigma_mm > 0" +
                        (t.kind == TargetKind::Pose ? " and sigma_deg > 0" : ""));

  CellIdentificationResult out(nominal);
  out.warnings = std::move(out_warnings_early);

  // Joints that never move, and the first and last that do.
  int first_moving = -1, last_moving = -1;
  for (int j = 0; j < nominal.dof(); ++j) {
    const double range = m.Q.row(j).maxCoeff() - m.Q.row(j).minCoeff();
    if (range < o.still_joint_deg * kDeg) {
      out.still_joints.push_back(j);
      continue;
    }
    if (first_moving < 0) first_moving = j;
    last_moving = j;
  }
  if (first_moving < 0) throw ConfigError(m.source + ": no joint moves in the measurements");
  // A joint that never moved reads its encoder's noise: at its mean value its parameters
  // trade exactly with its neighbours' (and are held), instead of nearly.
  for (int j : out.still_joints) m.Q.row(j).setConstant(measured.Q.row(j).mean());
  const int first_link = nominal.active_link(first_moving);
  const int last_link = nominal.active_link(last_moving);

  // The gauge: which kinematic parameters are held, and why.
  bool every_station_unknown = true, every_tip_target_unknown = true, any_tip_target = false;
  for (const auto& s : start.stations) every_station_unknown &= s.state == BlockState::Unknown;
  for (const auto& t : start.targets)
    if (t.link == TargetLink::Tip) {
      any_tip_target = true;
      every_tip_target_unknown &= t.state == BlockState::Unknown;
    }
  // The next origin's translation along the first moving joint's axis commutes with that
  // motion, and its rotation about that direction is one about the axis and a translation
  // the origin has anyway: both trade with the sensor frame too.
  int next_along_first_axis = -1;
  if (first_link + 1 < nominal.num_links()) {
    const ChainLink& l0 = nominal.links()[std::size_t(first_link)];
    const ChainLink& l1 = nominal.links()[std::size_t(first_link) + 1];
    if (l0.shape == LinkShape::Origin && l1.shape == LinkShape::Origin) {
      const Eigen::Vector3d a = l1.origin.R.transpose() * l0.axis.normalized();
      for (int k = 0; k < 3; ++k)
        if (std::abs(a[k]) > 1 - 1e-9) next_along_first_axis = k;
    }
  }
  // Each joint error term's regressor, rms over the measured configurations on the nominal
  // arm: a term that vanishes there (a vertical joint's torque, a link's mass on the axis
  // of the joint before it) has nothing to be identified from, and is held at zero.
  const Eigen::VectorXd term_rms = joint_error_regressor_rms(nominal, m.Q);
  const auto role_of = [&](const DhParameter& q) {
    if (o.hold_kinematics) return ParameterRole::HeldKinematics;
    if (q.kind == kJointError) {
      if (!(term_rms[q.term] > 1e-9 * term_rms.maxCoeff())) return ParameterRole::HeldNoLoad;
      // A harmonic of a joint that never moved is a constant: its zero's, held with it.
      const JointErrorTerm& t = nominal.joint_errors()->terms[std::size_t(q.term)];
      const bool still = std::find(out.still_joints.begin(), out.still_joints.end(), t.joint) !=
                         out.still_joints.end();
      return still && !t.compliance() ? ParameterRole::HeldStillJoint : ParameterRole::Estimated;
    }
    const ChainLink& l = nominal.links()[std::size_t(q.link)];
    const bool origin = l.shape == LinkShape::Origin;
    if (every_station_unknown) {
      if (q.link < first_link) return ParameterRole::HeldGauge;
      // Before (or commuting with) the first moving joint's motion: origin and zero; DH d, θ.
      if (q.link == first_link && (origin || q.kind == 1 || q.kind == 3))
        return ParameterRole::HeldGauge;
      if (q.link == first_link + 1 && next_along_first_axis >= 0 &&
          (q.kind == kOriginTranslationX + next_along_first_axis ||
           q.kind == kOriginRotationX + next_along_first_axis))
        return ParameterRole::HeldGauge;
    }
    if (any_tip_target && every_tip_target_unknown) {
      if (q.link > last_link) return ParameterRole::HeldGauge;
      if (q.link == last_link) {
        if (!origin || q.kind == 3) return ParameterRole::HeldGauge;
        // An origin's translation along, and rotation about, the joint axis commute with
        // the motion: a target offset takes them.
        for (int a = 0; a < 3; ++a)
          if (std::abs(l.axis[a]) > 1 - 1e-12 &&
              (q.kind == kOriginTranslationX + a || q.kind == kOriginRotationX + a))
            return ParameterRole::HeldGauge;
      }
    }
    // A revolute origin's rotation about its own axis is the joint's zero, its translation
    // along it the next origin's translation: exact duplicates, held so that the remaining
    // redundancies are linear and identification cannot drift along them.
    if (origin && !l.fixed && !l.prismatic && q.link + 1 < nominal.num_links() &&
        nominal.links()[std::size_t(q.link) + 1].shape == LinkShape::Origin)
      for (int a = 0; a < 3; ++a)
        if (std::abs(l.axis[a]) > 1 - 1e-12 &&
            (q.kind == kOriginTranslationX + a || q.kind == kOriginRotationX + a))
          return ParameterRole::HeldDuplicate;
    // Its rotation about the previous revolute joint's axis direction is that joint's zero
    // and a translation the origin has anyway: held too, so that no curved redundancy is
    // left for identification to drift along.
    // After a parallel axis, the tangential translation of the origin about that axis is
    // the previous joint's zero (and this one's): held, its distance kept.
    if (origin && q.link > 0 && q.kind >= kOriginTranslationX) {
      const ChainLink& prev = nominal.links()[std::size_t(q.link) - 1];
      if (prev.shape == LinkShape::Origin && !prev.fixed && !prev.prismatic) {
        const Eigen::Vector3d axis = prev.axis.normalized();
        const Eigen::Vector3d a = l.origin.R.transpose() * axis;
        if (q.kind >= kOriginRotationX && std::abs(a[q.kind - kOriginRotationX]) > 1 - 1e-9)
          return ParameterRole::HeldDuplicate;
        const Eigen::Vector3d own = l.axis.normalized();
        const Eigen::Vector3d off = l.origin.t - l.origin.t.dot(axis) * axis;
        if (q.kind < kOriginRotationX && !l.fixed && std::abs(own.dot(a)) > 1 - 1e-9 &&
            off.norm() > 1e-9) {
          const Eigen::Vector3d tangent = l.origin.R.transpose() * axis.cross(off).normalized();
          if (std::abs(tangent[q.kind - kOriginTranslationX]) > 1 - 1e-9)
            return ParameterRole::HeldDuplicate;
        }
      }
    }
    if (!l.fixed && q.kind == 3)
      for (int j : out.still_joints)
        if (nominal.active_link(j) == q.link) return ParameterRole::HeldStillJoint;
    return ParameterRole::Estimated;
  };
  const auto kinematic_name = [&](const DhParameter& q) {
    return parameter_name(nominal, q, o.link_names);
  };

  Problem p(nominal, m, start);
  std::vector<std::size_t> report_of_column;
  IdentificationOptions kin_options;
  kin_options.include_fixed_links = o.include_fixed_links;
  kin_options.joint_errors = o.joint_errors;
  p.all = identified_parameters(nominal, kin_options);
  for (std::size_t c = 0; c < p.all.size(); ++c) {
    const ParameterRole role = role_of(p.all[c]);
    out.parameters.push_back({kinematic_name(p.all[c]), "kinematic", role});
    if (role != ParameterRole::Estimated) continue;
    p.free.push_back(c);
    report_of_column.push_back(out.parameters.size() - 1);
  }
  p.columns = Eigen::Index(p.free.size());
  if (o.joint_error_prior_deg > 0) {
    // Each term's σ: the value that deflects its joint by joint_error_prior_deg, rms over
    // the measured configurations.
    for (std::size_t f = 0; f < p.free.size(); ++f) {
      const DhParameter& q = p.all[p.free[f]];
      // The joints form's compliances are few, and its arm's deflections can be degrees.
      if (q.kind == kJointError &&
          !nominal.joint_errors()->terms[std::size_t(q.term)].joint_compliance())
        p.joint_priors.push_back(
            {Eigen::Index(f), o.joint_error_prior_deg * kDeg / term_rms[q.term]});
    }
    p.prior_rows += Eigen::Index(p.joint_priors.size());
  }
  static const char* axis6[] = {"tx", "ty", "tz", "rx", "ry", "rz"};
  static const char* point3[] = {"x", "y", "z"};
  for (std::size_t i = 0; i < start.stations.size(); ++i) {
    const SensorStation& s = start.stations[i];
    if (s.state == BlockState::Known ||
        std::find(m.station.begin(), m.station.end(), s.station) == m.station.end())
      continue;  // given, or not measured: left as it is
    p.blocks.push_back({true, i, p.columns, 6});
    if (s.state == BlockState::Prior) p.prior_rows += 6;
    for (int a = 0; a < 6; ++a) {
      out.parameters.push_back({"sensor" + std::to_string(s.station) + "." + axis6[a], "sensor"});
      report_of_column.push_back(out.parameters.size() - 1);
    }
    p.columns += 6;
  }
  for (std::size_t i = 0; i < start.targets.size(); ++i) {
    const Target& t = start.targets[i];
    if (t.state == BlockState::Known ||
        std::find(m.target.begin(), m.target.end(), t.id) == m.target.end())
      continue;
    const int size = t.kind == TargetKind::Pose ? 6 : 3;
    p.blocks.push_back({false, i, p.columns, size});
    if (t.state == BlockState::Prior) p.prior_rows += size;
    for (int a = 0; a < size; ++a) {
      out.parameters.push_back(
          {"target" + std::to_string(t.id) + "." + (size == 6 ? axis6[a] : point3[a]), "target"});
      report_of_column.push_back(out.parameters.size() - 1);
    }
    p.columns += size;
  }

  // The start: the nominal arm with the cell registered.
  out.registration = register_cell(nominal, m, start);
  State s{nominal, Eigen::VectorXd::Zero(Eigen::Index(p.all.size())), out.registration.cell};
  refine_cell(p, s, o, out.registration);
  // Units and joint order: the measured points must spread over the workspace as the
  // registered nominal arm's do, whatever its errors.
  {
    Eigen::Matrix3Xd measured(3, m.size()), predicted(3, m.size());
    FkWorkspace ws(s.chain);
    for (Eigen::Index r = 0; r < m.size(); ++r) {
      s.chain.forward_frames(m.Q.col(r).data(), ws);
      measured.col(r) = measured_in_base(s.cell, m, r).t;
      predicted.col(r) =
          predicted_in_base(*s.cell.target(m.target[std::size_t(r)]), ws.frames.back()).t;
    }
    // Robustly: over the rows within 5 median distances (a lost beam at 0, 0, 0 is not the
    // workspace), the median distance from the coordinate-wise median.
    std::vector<double> d;
    for (Eigen::Index r = 0; r < m.size(); ++r)
      d.push_back((measured.col(r) - predicted.col(r)).norm());
    const double cut = std::max(5 * median(d), 1e-9);
    std::vector<Eigen::Index> inliers;
    for (Eigen::Index r = 0; r < m.size(); ++r)
      if (d[std::size_t(r)] <= cut) inliers.push_back(r);
    const auto spread = [&](const Eigen::Matrix3Xd& x) {
      Eigen::Vector3d centre;
      for (int a = 0; a < 3; ++a) {
        std::vector<double> v;
        for (Eigen::Index r : inliers) v.push_back(x(a, r));
        centre[a] = median(v);
      }
      std::vector<double> dist;
      for (Eigen::Index r : inliers) dist.push_back((x.col(r) - centre).norm());
      return median(dist);
    };
    const double sm = spread(measured), sp = spread(predicted);
    if (m.size() >= 3 && sp > 0 && !(sm > 0.67 * sp && sm < 1.5 * sp))
      throw ConfigError(m.source + ": the measured points spread over " + std::to_string(sm) +
                        " mm (median distance from their centre), the nominal arm's over " +
                        std::to_string(sp) +
                        " mm: the lengths are probably not in mm (another length unit), or the "
                        "joint angles not in degrees or not in the robot's joint order");
    if (out.registration.median_mm > std::max(10.0, 0.02 * sp))
      out.warnings.push_back(
          "the nominal arm with its cell fitted is " + std::to_string(out.registration.median_mm) +
          " mm (median) from the measured points, " +
          std::to_string(100 * out.registration.median_mm / sp) +
          " % of their spread: check the joint order and zeros, and the robot file");
  }

  // Joint errors start from the geometry and the cell fitted without them: from the nominal
  // arm their poorly determined combinations soak up the geometric error, far from where
  // their Jacobian (which holds the loads' lever arms fixed) holds.
  if (o.joint_errors.any() && !given_nominal.joint_errors() && !o.hold_kinematics) {
    CellIdentificationOptions plain = o;
    plain.joint_errors = {};
    plain.predict_on = nullptr;
    const CellIdentificationResult warm =
        warm_fit ? *warm_fit : identify_with_cell(given_nominal, measured, given, plain);
    // A warm start that has the terms too (a refit under another gravity) gives them.
    const bool with_terms = warm.chain.joint_errors() != nullptr;
    for (std::size_t c = 0; c < p.all.size(); ++c)
      if (p.all[c].kind != kJointError || with_terms)
        s.total[Eigen::Index(c)] = warm.parameters[c].change;
    s.chain = chain_at(p.nominal, p.all, s.total);
    s.cell = warm.cell;
  }

  const Eigen::Index M = m.size();
  std::vector<char> kept(std::size_t(M), 1);
  p.position_sigma.resize(M);
  p.rotation_sigma.resize(M);
  p.robust = Eigen::VectorXd::Ones(M);
  const bool pose = m.kind == TargetKind::Pose;
  // The row's own σ, or 0.
  const auto given_sigma_mm = [&](Eigen::Index r) {
    return m.sigma_mm.size() ? m.sigma_mm[r] : 0.0;
  };
  const auto given_sigma_rad = [&](Eigen::Index r) {
    return m.sigma_deg.size() ? m.sigma_deg[r] * kDeg : 0.0;
  };
  // A station's beam noise model, when any station has one (the rows are then whitened
  // by their full covariance).
  const auto beam_of = [&](Eigen::Index r) -> const BeamNoise& {
    return start.station(m.station[std::size_t(r)])->noise;
  };
  const bool beams = std::any_of(start.stations.begin(), start.stations.end(),
                                 [](const SensorStation& st) { return st.noise.any(); });
  // The isotropic part of row r's variance [mm²]: with a beam model the row's own σ is
  // its total (as the simulator and tracker software write it), the model its shape.
  const auto beam_mean_variance = [&](Eigen::Index r) {
    if (!beams) return 0.0;
    return beam_of(r).mean_variance(m.Y.col(r).head<3>().norm());
  };
  const auto own_isotropic_variance = [&](Eigen::Index r) {
    return std::max(0.0, given_sigma_mm(r) * given_sigma_mm(r) - beam_mean_variance(r));
  };
  // Unwhitened residuals of every row at `s`: distance [mm], angle [rad] and the position
  // difference in its station's frame [mm].
  Eigen::VectorXd dist, angle;
  Eigen::Matrix3Xd offset;
  const auto row_errors = [&](const State& st) {
    dist.resize(M);
    angle.setZero(M);
    offset.resize(3, M);
    FkWorkspace ws(st.chain);
    for (Eigen::Index r = 0; r < M; ++r) {
      st.chain.forward_frames(m.Q.col(r).data(), ws);
      const Pose pred =
          predicted_in_base(*st.cell.target(m.target[std::size_t(r)]), ws.frames.back());
      const Pose meas = measured_in_base(st.cell, m, r);
      dist[r] = (pred.t - meas.t).norm();
      offset.col(r) = st.cell.station(m.station[std::size_t(r)])->base_from_sensor.R.transpose() *
                      (pred.t - meas.t);
      if (pose) angle[r] = log_so3(pred.R * meas.R.transpose()).norm();
    }
  };
  // Σ^(-1/2) of row r's position in its station's frame.
  const auto whitening = [&](Eigen::Index r, double isotropic) {
    return beam_of(r).whitening(m.Y.col(r).head<3>(), isotropic);
  };
  // The smallest extra isotropic variance x >= 0 at which the median of the kept rows'
  // whitened position residuals is at most the χ₃ median (bisection: it falls with x).
  const auto extra_isotropic_variance = [&] {
    p.beam_whitening.resize(std::size_t(M));
    const auto median_at = [&](double x) {
      std::vector<double> u;
      for (Eigen::Index r = 0; r < M; ++r)
        if (kept[std::size_t(r)])
          u.push_back((whitening(r, own_isotropic_variance(r) + x) * offset.col(r)).norm());
      return median(u);
    };
    if (median_at(0) <= kChi3Median) return 0.0;
    double lo = 0, hi = 1e-6;
    while (median_at(hi) > kChi3Median && hi < 1e12) hi *= 4;
    for (int i = 0; i < 60; ++i) {
      const double mid = 0.5 * (lo + hi);
      (median_at(mid) > kChi3Median ? lo : hi) = mid;
    }
    return hi;
  };
  // Row r's position residual in units of its σ (whitened, with a beam model).
  const auto position_sigmas = [&](Eigen::Index r) {
    return beams ? (p.beam_whitening[std::size_t(r)] * offset.col(r)).norm()
                 : dist[r] / p.position_sigma[r];
  };
  // σ of each row: its own, widened by the residual scale the fit cannot explain; then the
  // M-estimator's weight.
  const auto reweigh = [&] {
    std::vector<double> d, a, gm, ga;
    for (Eigen::Index r = 0; r < M; ++r)
      if (kept[std::size_t(r)]) {
        d.push_back(dist[r]);
        a.push_back(angle[r]);
        gm.push_back(own_isotropic_variance(r) + beam_mean_variance(r));
        ga.push_back(given_sigma_rad(r) * given_sigma_rad(r));
      }
    const double sp = median(d) / kChi3Median, sa = median(a) / kChi3Median;
    const double extra_a = std::max(0.0, sa * sa - median(ga));
    // With a beam model the extra is the isotropic variance at which the median whitened
    // residual is the χ₃ median (the scale of an ellipsoid's residuals is not sp).
    const double extra_p = beams ? extra_isotropic_variance() : std::max(0.0, sp * sp - median(gm));
    out.residual_scale_mm = sp;
    double change = 0;
    for (Eigen::Index r = 0; r < M; ++r) {
      const double isotropic = own_isotropic_variance(r) + extra_p;
      p.position_sigma[r] = std::max(std::sqrt(isotropic + beam_mean_variance(r)), 1e-6);
      if (beams) p.beam_whitening[std::size_t(r)] = whitening(r, isotropic);
      p.rotation_sigma[r] =
          std::max(std::sqrt(given_sigma_rad(r) * given_sigma_rad(r) + extra_a), 1e-8);
      double u = position_sigmas(r);
      if (pose) u = std::hypot(u, angle[r] / p.rotation_sigma[r]);
      const double k = 2 * std::sqrt(double(residual_rows(m.kind)));
      double w = 1;
      if (o.loss == RobustLoss::Huber && u > k) w = k / u;
      if (o.loss == RobustLoss::Cauchy) w = 1 / (1 + (u / k) * (u / k));
      change = std::max(change, std::abs(w - p.robust[r]));
      p.robust[r] = w;
    }
    return change;
  };
  const auto fit = [&] {
    p.rows.clear();
    for (Eigen::Index r = 0; r < M; ++r)
      if (kept[std::size_t(r)]) p.rows.push_back(r);
    for (int round = 0; round < 10; ++round) {
      row_errors(s);
      const double change = reweigh();
      if (round > 0 && change < 1e-3) break;
      const int taken = solve(p, s, o);
      out.iterations += taken;
      if (taken >= o.max_iterations &&
          out.warnings.end() == std::find(out.warnings.begin(), out.warnings.end(), kNotConverged))
        out.warnings.push_back(kNotConverged);
    }
    row_errors(s);
    reweigh();
  };
  fit();
  // Rows beyond K σ: dropped, reported, and the fit repeated without them.
  for (int pass = 0; pass < 3 && o.reject_sigma > 0; ++pass) {
    bool dropped = false;
    for (Eigen::Index r = 0; r < M; ++r) {
      if (!kept[std::size_t(r)]) continue;
      double u = position_sigmas(r);
      if (pose) u = std::max(u, angle[r] / p.rotation_sigma[r]);
      if (u > o.reject_sigma) {
        kept[std::size_t(r)] = 0;
        out.rejected.push_back({r, dist[r], angle[r] / kDeg, u});
        dropped = true;
      }
    }
    if (!dropped) break;
    fit();
  }
  std::sort(out.rejected.begin(), out.rejected.end(),
            [](const RejectedRow& a, const RejectedRow& b) { return a.row < b.row; });

  // The observability report and the standard deviations, at the solution.
  p.robust = Eigen::VectorXd::Ones(M);
  Observability& ob = out.observability;
  ob.parameters = int(p.columns);
  ob.measurements = int(p.rows.size());
  ob.rows = int(p.residual_size());
  if (p.columns > 0) {
    Eigen::MatrixXd J;
    evaluate(p, s, &J);
    const Decomposition d = decompose(J, o.singular_cutoff);
    ob.rank = d.rank;
    ob.singular_values = d.s;
    ob.condition = d.rank ? d.s[0] / d.s[d.rank - 1] : 0;
    double log_sum = 0;
    for (int k = 0; k < d.rank; ++k) log_sum += std::log(d.s[k]);
    ob.o1 = d.rank ? std::exp(log_sum / d.rank) / std::sqrt(double(ob.measurements)) : 0;
    for (Eigen::Index k = d.rank; k < d.s.size(); ++k) {
      std::vector<std::pair<std::string, double>> direction;
      for (Eigen::Index c = 0; c < p.columns; ++c)
        if (std::abs(d.V(c, k)) >= 0.1)
          direction.push_back({out.parameters[report_of_column[std::size_t(c)]].name, d.V(c, k)});
      std::sort(direction.begin(), direction.end(), [](const auto& a, const auto& b) {
        return std::abs(a.second) > std::abs(b.second);
      });
      ob.unidentifiable.push_back(direction);
    }
    const Eigen::MatrixXd Vk = d.V.leftCols(d.rank);
    if (o.predict_on) {
      // C = D⁻¹ V_k S_k⁻² V_kᵀ D⁻¹ over the kept directions.
      const Eigen::MatrixXd W =
          d.scale.cwiseInverse().asDiagonal() * Vk * d.s.head(d.rank).cwiseInverse().asDiagonal();
      const MeasurementSet& test = *o.predict_on;
      if (test.dof() != nominal.dof() || test.kind != m.kind)
        throw ConfigError(test.source + ": not measurements of this arm's targets");
      Problem q(nominal, test, start);
      q.all = p.all;
      q.free = p.free;
      q.blocks = p.blocks;
      q.columns = p.columns;
      for (Eigen::Index r = 0; r < test.size(); ++r) q.rows.push_back(r);
      q.position_sigma = q.rotation_sigma = q.robust = Eigen::VectorXd::Ones(test.size());
      Eigen::MatrixXd Jt;
      evaluate(q, State{s.chain, s.total, s.cell}, &Jt);
      Eigen::Index rows = 0;
      double sum = 0;
      for (Eigen::Index r = 0; r < test.size(); ++r, ++rows)
        sum += (Jt.middleRows(r * residual_rows(m.kind), 3) * W).squaredNorm();
      out.predicted_rms_mm = std::sqrt(sum / double(std::max<Eigen::Index>(rows, 1)));
    }
    for (Eigen::Index c = 0; c < p.columns; ++c) {
      ParameterReport& rep = out.parameters[report_of_column[std::size_t(c)]];
      const double null_part =
          d.rank < p.columns ? d.V.row(c).tail(p.columns - d.rank).norm() : 0.0;
      rep.identifiable = null_part < 1e-3;
      const Eigen::VectorXd v = Vk.row(c).transpose().cwiseQuotient(d.s.head(d.rank));
      rep.std = rep.identifiable ? v.norm() / d.scale[c] : 0.0;
      if (c < Eigen::Index(p.free.size()))
        rep.change = s.total[Eigen::Index(p.free[std::size_t(c)])];
    }
  }
  // The cell's blocks: values, outcome and standard deviations.
  for (const CellBlock& b : p.blocks) {
    bool identifiable = true;
    Eigen::Vector3d std_t, std_r = Eigen::Vector3d::Zero();
    for (int a = 0; a < b.size; ++a) {
      ParameterReport& rep = out.parameters[report_of_column[std::size_t(b.column + a)]];
      identifiable &= rep.identifiable;
      (a < 3 ? std_t[a] : std_r[a - 3]) = a < 3 ? rep.std : rep.std / kDeg;
    }
    const BlockOutcome outcome =
        identifiable ? BlockOutcome::Identified : BlockOutcome::Unidentifiable;
    if (b.station) {
      SensorStation& st = s.cell.stations[b.index];
      st.outcome = outcome;
      st.std_mm = std_t;
      st.std_deg = std_r;
    } else {
      Target& tg = s.cell.targets[b.index];
      tg.outcome = outcome;
      tg.std_mm = std_t;
      tg.std_deg = std_r;
    }
  }
  double sp = 0, sa = 0;
  for (Eigen::Index r : p.rows) {
    sp += dist[r] * dist[r];
    sa += angle[r] * angle[r];
  }
  const double n = std::max<double>(1, double(p.rows.size()));
  out.rms_mm = std::sqrt(sp / n);
  out.rms_deg = std::sqrt(sa / n) / kDeg;
  if (double(ob.rows) < double(ob.parameters))
    out.warnings.push_back("fewer residuals (" + std::to_string(ob.rows) + ") than parameters (" +
                           std::to_string(ob.parameters) + "): measure more poses");
  out.chain = s.chain;
  if (const JointErrors* e = s.chain.joint_errors()) {
    auto with_std = std::make_shared<JointErrors>(*e);
    with_std->std = Eigen::VectorXd::Zero(e->values.size());
    for (std::size_t c = 0; c < p.all.size(); ++c)
      if (p.all[c].kind == kJointError && p.all[c].term < with_std->std.size())
        with_std->std[p.all[c].term] = out.parameters[c].std;
    out.chain = s.chain.with_joint_errors(std::move(with_std));
  }
  out.cell = s.cell;
  return out;
}

}  // namespace

CellIdentificationResult identify_with_cell(const SerialChain& nominal,
                                            const MeasurementSet& measured, const SensorCell& given,
                                            const CellIdentificationOptions& o) {
  if (!given.gravity_in_sensor || !(o.joint_errors.any() || nominal.joint_errors()))
    return identify_in_base_gravity(nominal, measured, given, o, nullptr);
  // Gravity from the sensor's frame: the station's rotation from the fit without joint
  // errors (which gravity does not enter), then the fit with them under that gravity. The
  // joint errors the first fit lacked bias its station a little, and the fit with them
  // moves it: again with the gravity of the station found, until it no longer moves it
  // (the coupling is weak: each pass shrinks the change some 1e4-fold).
  SensorCell cell = given;
  cell.gravity_in_sensor.reset();
  CellIdentificationOptions plain = o;
  plain.joint_errors = {};
  plain.predict_on = nullptr;
  const CellIdentificationResult first =
      identify_in_base_gravity(nominal.with_joint_errors(nullptr), measured, cell, plain, nullptr);
  int id = given.gravity_station;
  if (id < 0 && !measured.station.empty())
    id = *std::min_element(measured.station.begin(), measured.station.end());
  if (std::find(measured.station.begin(), measured.station.end(), id) == measured.station.end())
    throw ConfigError("the cell's gravity is in station " + std::to_string(id) +
                      "'s frame (gravity_station), which " + measured.source + " does not measure");
  const auto in_base = [&](const SensorCell& c) -> Eigen::Vector3d {
    return c.station(id)->base_from_sensor.R * *given.gravity_in_sensor;
  };
  const CellIdentificationResult* warm =
      o.joint_errors.any() && !nominal.joint_errors() && !o.hold_kinematics ? &first : nullptr;
  Eigen::Vector3d gravity = in_base(first.cell);
  CellIdentificationResult out =
      identify_in_base_gravity(nominal.with_gravity(gravity), measured, cell, o, warm);
  for (int pass = 0; pass < 4; ++pass) {
    const Eigen::Vector3d moved = in_base(out.cell);
    // 1e-6 of a direction changes a deflection by as much: far below any tracker's noise.
    if ((moved - gravity).norm() <= 1e-6 * given.gravity_in_sensor->norm()) break;
    gravity = moved;
    // From the last fit: the change of gravity moves its terms very little.
    const CellIdentificationResult last = out;
    out = identify_in_base_gravity(nominal.with_gravity(gravity), measured, cell, o,
                                   warm ? &last : nullptr);
  }
  out.cell.gravity_in_sensor = given.gravity_in_sensor;
  out.cell.gravity_station = given.gravity_station;
  return out;
}

namespace {

// Every station and target of `cell` free, unit weights.
Problem free_problem(const SerialChain& chain, const MeasurementSet& m, const SensorCell& cell,
                     const std::vector<DhParameter>& params) {
  Problem p(chain, m, cell);
  p.all = params;
  for (std::size_t c = 0; c < params.size(); ++c) p.free.push_back(c);
  p.columns = Eigen::Index(params.size());
  for (std::size_t i = 0; i < cell.stations.size(); ++i) {
    p.blocks.push_back({true, i, p.columns, 6});
    p.columns += 6;
  }
  for (std::size_t i = 0; i < cell.targets.size(); ++i) {
    const int size = cell.targets[i].kind == TargetKind::Pose ? 6 : 3;
    p.blocks.push_back({false, i, p.columns, size});
    p.columns += size;
  }
  for (Eigen::Index r = 0; r < m.size(); ++r) p.rows.push_back(r);
  p.position_sigma = p.rotation_sigma = p.robust = Eigen::VectorXd::Ones(m.size());
  return p;
}

SensorCell without_priors(SensorCell cell) {
  for (auto& s : cell.stations) s.state = BlockState::Unknown;
  for (auto& t : cell.targets) t.state = BlockState::Unknown;
  return cell;
}

}  // namespace

MeasurementLinearization linearize_measurements(const SerialChain& chain, const MeasurementSet& m,
                                                const SensorCell& cell,
                                                const std::vector<DhParameter>& params) {
  const SensorCell free = without_priors(complete_cell(cell, m, "the cell"));
  const Problem p = free_problem(chain, m, free, params);
  MeasurementLinearization out;
  out.residual = evaluate(p, State{chain, Eigen::VectorXd::Zero(Eigen::Index(params.size())), free},
                          &out.jacobian);
  return out;
}

std::pair<SerialChain, SensorCell> step_measurement_model(const SerialChain& chain,
                                                          const SensorCell& cell,
                                                          const std::vector<DhParameter>& params,
                                                          const Eigen::VectorXd& step) {
  const MeasurementSet none;
  const Problem p = free_problem(chain, none, cell, params);
  const State s =
      apply_step(p, State{chain, Eigen::VectorXd::Zero(Eigen::Index(params.size())), cell}, step);
  return {s.chain, s.cell};
}

}  // namespace alcal
