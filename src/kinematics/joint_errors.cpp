#include "alcal/kinematics/joint_errors.hpp"

#include <algorithm>
#include <cmath>

#include "alcal/core/error.hpp"

namespace alcal {

ComplianceForm compliance_form_from_string(const std::string& name) {
  if (name == "none") return ComplianceForm::None;
  if (name == "lumped") return ComplianceForm::Lumped;
  if (name == "joints") return ComplianceForm::Joints;
  throw ConfigError("unknown compliance form '" + name + "' (none, lumped or joints)");
}

std::string to_string(ComplianceForm f) {
  return f == ComplianceForm::Lumped ? "lumped" : f == ComplianceForm::Joints ? "joints" : "none";
}

std::string to_string(const JointErrorShape& s) {
  std::string text =
      "compliance " + to_string(s.compliance) + ", " + std::to_string(s.harmonics) + " harmonics";
  if (s.gear_harmonics > 0)
    text += ", " + std::to_string(s.gear_harmonics) + " harmonics of the motors' angles";
  if (s.payload_kg > 0) text += ", a payload of " + std::to_string(s.payload_kg) + " kg";
  return text;
}

const char* asking_field(const JointErrorShape& s) {
  if (s.compliance == ComplianceForm::None && s.harmonics > 0) return "harmonics";
  if (s.compliance == ComplianceForm::None && s.gear_harmonics > 0) return "gear_harmonics";
  return "compliance";
}

void check_asked_joint_errors(const SerialChain& chain, const JointErrorShape& asked) {
  const JointErrors* own = chain.joint_errors();
  if (!asked.any() || !own || own->shape == asked) return;
  throw ConfigError("robot '" + chain.name() + "' already has joint errors (" +
                    to_string(own->shape) + "), not the ones asked for (" + to_string(asked) +
                    "): identify them from a robot without joint errors");
}

void JointErrorShape::validate() const {
  if (harmonics < 0 || harmonics > 16)
    throw FieldError("harmonics", " = " + std::to_string(harmonics) + "; must be in [0, 16]");
  if (gear_harmonics < 0 || gear_harmonics > 16)
    throw FieldError("gear_harmonics",
                     " = " + std::to_string(gear_harmonics) + "; must be in [0, 16]");
  for (double n : gear_ratios)
    if (!(n >= 0 && std::isfinite(n)))
      throw FieldError("gear_ratios", " has " + std::to_string(n) + "; a ratio must be >= 0");
  const bool any_ratio =
      std::any_of(gear_ratios.begin(), gear_ratios.end(), [](double n) { return n > 0; });
  if (gear_harmonics > 0 && !any_ratio)
    throw FieldError("gear_ratios", " are not given; gear harmonics need a joint's gear ratio");
  if (gear_harmonics == 0 && !gear_ratios.empty())
    throw FieldError("gear_ratios", " are set without gear harmonics");
  if (!(payload_kg >= 0 && std::isfinite(payload_kg)))
    throw FieldError("payload_kg", " = " + std::to_string(payload_kg) + "; must be >= 0");
  if (!payload_com_mm.allFinite()) throw FieldError("payload_com_mm", " is not finite");
  if (payload_kg == 0 && !payload_com_mm.isZero())
    throw FieldError("payload_com_mm", " is set without a payload mass");
  if (payload_kg > 0 && compliance != ComplianceForm::Joints)
    throw FieldError("payload_kg",
                     " is set; a payload enters the gravity torques of compliance form joints");
}

std::vector<JointErrorTerm> joint_error_terms(const SerialChain& chain,
                                              const JointErrorShape& shape) {
  shape.validate();
  if (shape.gear_harmonics > 0 && int(shape.gear_ratios.size()) != chain.dof())
    throw FieldError("gear_ratios", " has " + std::to_string(shape.gear_ratios.size()) +
                                        " ratios; robot '" + chain.name() + "' has " +
                                        std::to_string(chain.dof()) + " joints");
  std::vector<JointErrorTerm> terms;
  auto revolute = [&](int j) {
    const ChainLink& l = chain.links()[std::size_t(chain.active_link(j))];
    return l.shape == LinkShape::Dh || !l.prismatic;
  };
  for (int j = 0; j < chain.dof(); ++j) {
    if (!revolute(j)) continue;
    for (int h = 1; h <= shape.harmonics; ++h)
      for (bool cosine : {false, true}) terms.push_back({j, h, cosine, -1, -1});
    const double ratio = shape.gear_harmonics > 0 ? shape.gear_ratios[std::size_t(j)] : 0;
    if (ratio > 0)
      for (int h = 1; h <= shape.gear_harmonics; ++h)
        for (bool cosine : {false, true}) terms.push_back({j, h, cosine, -1, -1, ratio});
  }
  if (shape.compliance == ComplianceForm::Joints)
    for (int j = 0; j < chain.dof(); ++j)
      if (revolute(j)) terms.push_back({j, 0, false, -1, -1});
  if (shape.compliance == ComplianceForm::Lumped)
    for (int j = 0; j < chain.dof(); ++j) {
      if (!revolute(j)) continue;
      for (int k = chain.active_link(j); k < chain.num_links(); ++k)
        for (int m = -1; m < 3; ++m) terms.push_back({j, 0, false, k, m});
    }
  return terms;
}

std::string term_name(const JointErrorTerm& t) {
  const std::string j = "j" + std::to_string(t.joint);
  if (t.joint_compliance()) return j + " compliance";
  if (!t.compliance())
    return j + (t.gear_ratio > 0 ? " gear" : "") + (t.cosine ? " cos " : " sin ") +
           (t.harmonic > 1 ? std::to_string(t.harmonic) : "") + "q";
  const std::string link = j + " link " + std::to_string(t.link);
  return t.moment < 0 ? link + " mass" : link + " moment " + "xyz"[t.moment];
}

std::string term_unit(const JointErrorTerm& t) {
  if (!t.compliance()) return "rad";
  if (t.joint_compliance()) return "rad/(N m)";
  return t.moment < 0 ? "rad kg/(N m)" : "rad kg m/(N m)";
}

JointErrors zero_joint_errors(const SerialChain& chain, const JointErrorShape& shape) {
  JointErrors e;
  e.shape = shape;
  e.gravity = chain.gravity();
  e.terms = joint_error_terms(chain, shape);
  e.values = Eigen::VectorXd::Zero(Eigen::Index(e.terms.size()));
  if (shape.compliance != ComplianceForm::Joints) return e;
  if (!chain.has_loads())
    throw ConfigError("robot '" + chain.name() +
                      "': compliance form joints needs the links' masses and centres of mass "
                      "(<inertial> in a URDF, mass_kg and com_mm of a TOML robot file's links), "
                      "and no link of this chain has one (the lumped form needs none)");
  for (const ChainLink& l : chain.links()) e.loads.push_back({l.mass_kg, l.moment_kg_mm});
  e.loads.back().mass_kg += shape.payload_kg;
  e.loads.back().moment_kg_mm += shape.payload_kg * shape.payload_com_mm;
  return e;
}

Eigen::VectorXd joint_error_regressor_rms(const SerialChain& chain, const Eigen::MatrixXd& Q) {
  const JointErrors* e = chain.joint_errors();
  if (!e) return {};
  Eigen::VectorXd r(e->values.size());
  Eigen::VectorXd rms = Eigen::VectorXd::Zero(e->values.size());
  FkWorkspace geometric(chain);
  for (Eigen::Index n = 0; n < Q.cols(); ++n) {
    chain.geometric_frames(Q.col(n).data(), geometric);
    joint_error_regressors(chain, *e, Q.col(n).data(), geometric, r);
    rms += r.cwiseAbs2();
  }
  return (rms / double(Q.cols())).cwiseSqrt();
}

void joint_error_regressors(const SerialChain& chain, const JointErrors& errors, const double* q,
                            const FkWorkspace& geometric, Eigen::Ref<Eigen::VectorXd> r) {
  ALCAL_ASSERT(r.size() == Eigen::Index(errors.terms.size()));
  // The axis of the joint the last compliance term belonged to, kept across its terms.
  int axis_joint = -1;
  Eigen::Vector3d z, o;
  for (std::size_t p = 0; p < errors.terms.size(); ++p) {
    const JointErrorTerm& t = errors.terms[p];
    if (!t.compliance()) {
      const double angle = t.frequency() * q[t.joint];
      r[Eigen::Index(p)] = t.cosine ? std::cos(angle) : std::sin(angle);
      continue;
    }
    if (t.joint != axis_joint) {
      chain.joint_axis(chain.active_link(t.joint), geometric, z, o);
      axis_joint = t.joint;
    }
    if (t.joint_compliance()) {
      // τ_j of the known loads outboard of the joint [N m].
      Eigen::Vector3d arm = Eigen::Vector3d::Zero();  // Σ m_k (p_k + R_k c_k − o) [kg m]
      for (int k = chain.active_link(t.joint); k < chain.num_links(); ++k) {
        const Pose& after = geometric.frames[std::size_t(k) + 1];
        const LinkLoad& load = errors.loads[std::size_t(k)];
        arm += (load.mass_kg * (after.t - o) + after.R * load.moment_kg_mm) * 1e-3;
      }
      r[Eigen::Index(p)] = z.dot(arm.cross(errors.gravity));
      continue;
    }
    const Pose& after = geometric.frames[std::size_t(t.link) + 1];
    const Eigen::Vector3d lever = t.moment < 0 ? Eigen::Vector3d((after.t - o) * 1e-3)
                                               : Eigen::Vector3d(after.R.col(t.moment));
    r[Eigen::Index(p)] = z.dot(lever.cross(errors.gravity));
  }
}

}  // namespace alcal
