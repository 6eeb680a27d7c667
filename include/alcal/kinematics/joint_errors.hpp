#pragma once
// What a joint-origin table cannot hold, as parameters identified with it: the angle a
// joint really has is the commanded one plus a deflection,
//   q*_j = q_j + δq_j(q),   δq_j = Σ_p r_p(q) θ_p   over the terms p of joint j,
// linear in the parameters θ (docs/model-kinds.md, "Joint errors"):
//   transmission  r = sin(h q_j), cos(h q_j), h = 1..K: a gear's or an encoder's periodic
//                 error (θ in rad); with the joint's gear ratio N_j known, also
//                 r = sin(h N_j q_j), cos(h N_j q_j), h = 1..K_gear: the errors that repeat
//                 with every turn of the motor (its encoder, the wave generator);
//   compliance    the deflection c_j τ_j under the gravity torque τ_j the joint carries,
//                 τ_j = z_j · Σ_{k ≥ link(j)} (m_k (p_k − o_j) + R_k s_k) × g, with link k's
//                 mass m_k and first mass moment s_k = m_k c_k (in the frame after link k,
//                 at p_k with rotation R_k), the axis z_j through o_j. Joints form: the
//                 masses and moments are known (the links' loads, serial_chain.hpp, and a
//                 payload at the tip) and c_j [rad/(N m)] is the parameter, one per joint,
//                 r = τ_j. Lumped form: the products c_j m_k [rad kg / (N m)] and c_j s_k
//                 [rad kg m / (N m)] are the parameters, 4 per joint and outboard link, for
//                 arms whose masses are not known: r = z_j · ((p_k − o_j) × g) for the mass
//                 and z_j · (R_k e_a × g) for the moment's axis a.
// The deflection is evaluated on the chain's own geometry at the commanded angles (first
// order: the deflection does not move the loads). Revolute joints only.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "alcal/kinematics/serial_chain.hpp"

namespace alcal {

enum class ComplianceForm : std::uint8_t { None, Lumped, Joints };
// "none", "lumped", "joints"
ComplianceForm compliance_form_from_string(const std::string& name);
std::string to_string(ComplianceForm f);

// Which terms a model has.
struct JointErrorShape {
  ComplianceForm compliance = ComplianceForm::None;
  int harmonics = 0;  // K
  // Harmonics of the motor's angle N_j q_j: K_gear, and one ratio N_j per joint (0: not
  // known, no such terms on that joint). The ratios are the arm's; they are here because
  // which terms exist depends on them.
  int gear_harmonics = 0;
  std::vector<double> gear_ratios{};
  // Joints form: a known payload at the tip, its mass and centre of mass in the tip frame.
  double payload_kg = 0;
  Eigen::Vector3d payload_com_mm = Eigen::Vector3d::Zero();
  bool any() const {
    return compliance != ComplianceForm::None || harmonics > 0 || gear_harmonics > 0;
  }
  void validate() const;  // throws FieldError naming the field
  bool operator==(const JointErrorShape&) const = default;
};
// "compliance lumped, 3 harmonics" (and the gear harmonics and the payload's mass when there
// are).
std::string to_string(const JointErrorShape& s);
// The name of a field of `s` that asks for terms ("compliance", "harmonics" or
// "gear_harmonics"), for errors that refuse joint errors; "compliance" when none does.
const char* asking_field(const JointErrorShape& s);
// Throws ConfigError when `asked` has terms and `chain` already has joint errors of another
// shape: identification identifies a chain's own terms.
void check_asked_joint_errors(const SerialChain& chain, const JointErrorShape& asked);

// One parameter: a harmonic of joint `joint` (harmonic h >= 1, sine or cosine; of the
// motor's angle N q when gear_ratio N > 0), a
// compliance product of joint `joint` with link `link`'s mass (moment -1) or the
// moment's axis 0..2 (harmonic 0), or joint `joint`'s compliance (harmonic 0, link -1).
struct JointErrorTerm {
  int joint = 0;
  int harmonic = 0;
  bool cosine = false;
  int link = -1;
  int moment = -1;
  double gear_ratio = 0;
  bool compliance() const { return harmonic == 0; }
  // The multiple of the joint angle a transmission term's sine or cosine takes.
  double frequency() const { return gear_ratio > 0 ? harmonic * gear_ratio : harmonic; }
  bool joint_compliance() const { return harmonic == 0 && link < 0; }
};
// The terms of `shape` on `chain`, in order: every joint's harmonics (of the joint angle,
// then of the motor's), then every joint's
// compliance products (outboard links in chain order, mass before the moment's x, y, z).
std::vector<JointErrorTerm> joint_error_terms(const SerialChain& chain,
                                              const JointErrorShape& shape);
// A name for reports and files: "j3 sin 2q", "j3 gear cos 2q" (the motor's angle),
// "j3 link 5 mass", "j3 link 5 moment y", "j3 compliance".
std::string term_name(const JointErrorTerm& t);
// The term's unit: "rad", "rad kg/(N m)", "rad kg m/(N m)" or "rad/(N m)".
std::string term_unit(const JointErrorTerm& t);

// A link's known load: mass [kg] and first mass moment m·c [kg mm] in the frame after it.
struct LinkLoad {
  double mass_kg = 0;
  Eigen::Vector3d moment_kg_mm = Eigen::Vector3d::Zero();
};

// A chain's joint errors: the shape, gravity and one value per term.
struct JointErrors {
  JointErrorShape shape;
  Eigen::Vector3d gravity{0, 0, -9.81};  // [m/s^2] in the frame of the poses
  std::vector<JointErrorTerm> terms;     // joint_error_terms(chain, shape)
  Eigen::VectorXd values;                // θ, one per term
  // Each value's standard deviation from the identification that made it (empty: not
  // known). The robot file keeps it; it changes no prediction, and other files leave it out.
  Eigen::VectorXd std;
  // Joints form: every link's load (the chain's, the payload added to the last link).
  std::vector<LinkLoad> loads;
};
// Zero-valued joint errors of `shape` for `chain` (gravity and loads: the chain's). Throws
// ConfigError for the joints form on a chain whose links carry no load.
JointErrors zero_joint_errors(const SerialChain& chain, const JointErrorShape& shape);

// r_p(q) of every term, from the frames of the chain's geometry at the commanded angles
// q (SerialChain::geometric_frames); r has one entry per term.
void joint_error_regressors(const SerialChain& chain, const JointErrors& errors, const double* q,
                            const FkWorkspace& geometric, Eigen::Ref<Eigen::VectorXd> r);

// Each of the chain's joint error terms' regressor, rms over the columns of Q (dof × N
// [rad], N >= 1); empty for a chain without joint errors.
Eigen::VectorXd joint_error_regressor_rms(const SerialChain& chain, const Eigen::MatrixXd& Q);

}  // namespace alcal
