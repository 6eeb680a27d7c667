#include "alcal/export/c_header.hpp"

#include <cctype>
#include <charconv>
#include <cmath>
#include <sstream>

#include "alcal/core/error.hpp"
#include "alcal/kinematics/joint_errors.hpp"

namespace alcal {
namespace {

bool is_c_identifier(const std::string& s) {
  if (s.empty() || std::isdigit(static_cast<unsigned char>(s[0]))) return false;
  for (const char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
  return true;
}

// The shortest decimal that reads back as the same float, as a C float literal.
std::string float_literal(double value) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, static_cast<float>(value));
  std::string s(buf, r.ptr);
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return s + "f";
}

// Emits `static const float <name>[n] = {...};`, eight numbers a line.
template <class Get>
void float_array(std::ostringstream& out, const std::string& name, Eigen::Index n, Get get,
                 const std::string& comment) {
  out << "/* " << comment << " */\n";
  out << "static const float " << name << "[" << n << "] = {";
  for (Eigen::Index i = 0; i < n; ++i) {
    out << (i % 8 == 0 ? "\n  " : " ") << float_literal(get(i)) << (i + 1 < n ? "," : "");
  }
  out << "\n};\n";
}

std::string upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

const char* activation_name(Activation a) {
  switch (a) {
    case Activation::Relu:
      return "relu";
    case Activation::Tanh:
      return "tanh";
  }
  return nullptr;
}

template <class T>
void int_array(std::ostringstream& out, const char* type, const std::string& name,
               const std::vector<T>& v, const std::string& comment) {
  out << "/* " << comment << " */\n"
      << "static const " << type << " " << name << "[" << v.size() << "] = {";
  for (std::size_t i = 0; i < v.size(); ++i) out << (i ? ", " : "") << int(v[i]);
  out << "};\n";
}

bool any_term(const JointErrors& e, bool (*is)(const JointErrorTerm&)) {
  for (const JointErrorTerm& t : e.terms)
    if (is(t)) return true;
  return false;
}
bool lumped_term(const JointErrorTerm& t) { return t.compliance() && !t.joint_compliance(); }
bool joint_term(const JointErrorTerm& t) { return t.joint_compliance(); }
bool compliance_term(const JointErrorTerm& t) { return t.compliance(); }

// The joint error terms (joint_errors.hpp) as tables: what each term is and its value, and
// for compliance the gravity, the active links and (joints form) every link's load.
void emit_joint_error_tables(std::ostringstream& o, const std::string& p, const DhChain& c,
                             const JointErrors& e) {
  std::vector<int> joint, cosine, link, moment;
  for (const JointErrorTerm& t : e.terms) {
    joint.push_back(t.joint), cosine.push_back(t.cosine);
    link.push_back(t.link), moment.push_back(t.moment);
  }
  o << "/* joint errors: the joints reach q + sum of value x term(q) when commanded q */\n";
  int_array(o, "signed char", p + "_je_joint", joint, "the joint each term deflects");
  float_array(
      o, p + "_je_frequency", Eigen::Index(e.terms.size()),
      [&](Eigen::Index i) { return e.terms[std::size_t(i)].frequency(); },
      "a transmission term's multiple of its joint's angle (harmonic x gear ratio for the "
      "motor's), 0 for compliance");
  int_array(o, "unsigned char", p + "_je_cosine", cosine, "1: the cosine harmonic");
  int_array(o, "signed char", p + "_je_link", link,
            "compliance: the link whose load the term carries, -1 every outboard load");
  int_array(o, "signed char", p + "_je_moment", moment,
            "compliance: -1 the link's mass, 0..2 its mass moment's axis");
  float_array(
      o, p + "_je_value", Eigen::Index(e.values.size()),
      [&](Eigen::Index i) { return e.values[i]; },
      "each term's value [rad per unit of its regressor]");
  if (!any_term(e, compliance_term)) return;
  float_array(
      o, p + "_gravity", 3, [&](Eigen::Index i) { return e.gravity[i]; },
      "gravity in the base frame [m/s^2]");
  std::vector<int> active;
  for (int j = 0; j < c.dof(); ++j) active.push_back(c.active_link(j));
  int_array(o, "signed char", p + "_joint_link", active, "the link each active joint moves");
  if (!any_term(e, joint_term)) return;
  const Eigen::Index L = Eigen::Index(e.loads.size());
  float_array(
      o, p + "_load_mass", L, [&](Eigen::Index i) { return e.loads[std::size_t(i)].mass_kg; },
      "each link's load: mass [kg]");
  float_array(
      o, p + "_load_moment", 3 * L,
      [&](Eigen::Index i) { return e.loads[std::size_t(i / 3)].moment_kg_mm[i % 3]; },
      "each link's load: mass moment in the frame after it [kg mm], x y z a link");
}

// The start of a DH link's step in the emitted C, from frame R (row-major) at joint angles
// q: the link's cos and sin of theta and alpha, then per row r of R its x and y turned by
// theta (c0, c1) and its z (c2).
std::string dh_step_start(const std::string& p) {
  return "    const int j = " + p + "_link_joint[i];\n" + "    const float ct = j < 0 ? " + p +
         "_link_cos_fixed[i] : cosf(" + p + "_link_offset[i] + q[j]);\n" +
         "    const float st = j < 0 ? " + p + "_link_sin_fixed[i] : sinf(" + p +
         "_link_offset[i] + q[j]);\n" + "    const float ca = " + p +
         "_link_cos_alpha[i], sa = " + p + "_link_sin_alpha[i];\n" +
         "    for (r = 0; r < 3; ++r) {\n" +
         "      const float c0 = ct * R[3 * r] + st * R[3 * r + 1];\n" +
         "      const float c1 = ct * R[3 * r + 1] - st * R[3 * r];\n" +
         "      const float c2 = R[3 * r + 2];\n";
}

// p_origin_step: an origin link (URDF joint) from frame R (row-major), t: the fixed origin,
// then the joint's rotation about its axis (Rodrigues), an active link only.
void emit_origin_step(std::ostringstream& o, const std::string& p) {
  o << "\n/* Link i of origin form (a URDF joint) after frame R (row-major), t [mm]: its fixed\n"
    << " * origin, then for an active joint the rotation by q about its axis. */\n"
    << "static inline void " << p
    << "_origin_step(const float *R, const float *t, int i, const float *q, float *Rn, float "
       "*tn)\n{\n"
    << "  const float *A = " << p << "_link_origin_R + 9 * i, *b = " << p
    << "_link_origin_t + 3 * i;\n"
    << "  const int j = " << p << "_link_joint[i];\n"
    << "  float M[9], K[9];\n"
    << "  int r, c;\n"
    << "  for (r = 0; r < 3; ++r) {\n"
    << "    tn[r] = t[r] + R[3 * r] * b[0] + R[3 * r + 1] * b[1] + R[3 * r + 2] * b[2];\n"
    << "    for (c = 0; c < 3; ++c)\n"
    << "      M[3 * r + c] = R[3 * r] * A[c] + R[3 * r + 1] * A[3 + c] + R[3 * r + 2] * A[6 + c];\n"
    << "  }\n"
    << "  if (j < 0) {\n"
    << "    for (r = 0; r < 9; ++r) Rn[r] = M[r];\n"
    << "    return;\n"
    << "  }\n"
    << "  {\n"
    << "    const float *k = " << p << "_link_axis + 3 * i;\n"
    << "    const float v = " << p << "_link_offset[i] + q[j];\n"
    << "    const float cv = cosf(v), sv = sinf(v), w = 1.0f - cv;\n"
    << "    K[0] = cv + w * k[0] * k[0]; K[1] = w * k[0] * k[1] - sv * k[2]; K[2] = w * k[0] * "
       "k[2] "
       "+ sv * k[1];\n"
    << "    K[3] = w * k[1] * k[0] + sv * k[2]; K[4] = cv + w * k[1] * k[1]; K[5] = w * k[1] * "
       "k[2] "
       "- sv * k[0];\n"
    << "    K[6] = w * k[2] * k[0] - sv * k[1]; K[7] = w * k[2] * k[1] + sv * k[0]; K[8] = cv + w "
       "* "
       "k[2] * k[2];\n"
    << "    for (r = 0; r < 3; ++r)\n"
    << "      for (c = 0; c < 3; ++c)\n"
    << "        Rn[3 * r + c] = M[3 * r] * K[c] + M[3 * r + 1] * K[3 + c] + M[3 * r + 2] * K[6 + "
       "c];\n"
    << "  }\n"
    << "}\n";
}

// p_frames (every frame of the base at q) and p_deflect (the angles the joints reach).
void emit_deflection(std::ostringstream& o, const std::string& p, const DhChain& c,
                     const JointErrors& e) {
  const std::string L = std::to_string(c.num_links()), F = std::to_string(c.num_links() + 1);
  const bool compliance = any_term(e, compliance_term);
  if (compliance)
    o << "\n/* Every frame of the base robot at q [rad] (frame 0 the base, frame i + 1 after\n"
      << " * link i): R row-major, t [mm]. */\n"
      << "static inline void " << p << "_frames(const float *q, float FR[9 * " << F
      << "], float Ft[3 * " << F << "])\n{\n"
      << "  int i, r;\n"
      << "  for (i = 0; i < 9; ++i) FR[i] = " << p << "_base_R[i];\n"
      << "  for (i = 0; i < 3; ++i) Ft[i] = " << p << "_base_t[i];\n"
      << "  for (i = 0; i < " << L << "; ++i) {\n"
      << "    const float *R = FR + 9 * i, *t = Ft + 3 * i;\n"
      << "    float *Rn = FR + 9 * (i + 1), *tn = Ft + 3 * (i + 1);\n"
      << (c.all_dh() ? ""
                     : "    if (" + p + "_link_shape[i]) {\n      " + p +
                           "_origin_step(R, t, i, q, Rn, tn);\n      continue;\n    }\n")
      << dh_step_start(p) << "      tn[r] = t[r] + " << p << "_link_a[i] * c0 + " << p
      << "_link_d[i] * c2;\n"
      << "      Rn[3 * r] = c0;\n"
      << "      Rn[3 * r + 1] = ca * c1 + sa * c2;\n"
      << "      Rn[3 * r + 2] = ca * c2 - sa * c1;\n"
      << "    }\n"
      << "  }\n"
      << "}\n";
  o << "\n/* The angles [rad] the joints reach when commanded q [rad]. A compliance term's\n"
    << " * regressor is z . (lever x g): z the joint's axis through o, the lever a load's arm\n"
    << " * [m] about o (a link's mass), a frame axis (its mass moment), or their sum weighted\n"
    << " * by the known loads (the joint's compliance). */\n"
    << "static inline void " << p << "_deflect(const float *q, float *qs)\n{\n";
  if (compliance) o << "  float FR[9 * " << F << "], Ft[3 * " << F << "];\n";
  o << "  int n, i;\n"
    << "  for (i = 0; i < " << c.dof() << "; ++i) qs[i] = q[i];\n";
  if (compliance) o << "  " << p << "_frames(q, FR, Ft);\n";
  o << "  for (n = 0; n < " << e.terms.size() << "; ++n) {\n"
    << "    const int j = " << p << "_je_joint[n];\n"
    << "    float r = 0.0f;\n"
    << "    if (" << p << "_je_frequency[n] > 0.0f) {\n"
    << "      const float angle = " << p << "_je_frequency[n] * q[j];\n"
    << "      r = " << p << "_je_cosine[n] ? cosf(angle) : sinf(angle);\n"
    << "    }";
  if (compliance) {
    o << " else {\n"
      << "      const int a = " << p << "_joint_link[j];\n";
    if (c.all_dh())
      o << "      const float *z = FR + 9 * a, *o = Ft + 3 * a, *g = " << p << "_gravity;\n";
    else  // an origin link's axis is its own, through the frame after it
      o << "      const float *g = " << p << "_gravity, *u = " << p << "_link_axis + 3 * a;\n"
        << "      const float *F = FR + 9 * (a + " << p << "_link_shape[a]);\n"
        << "      const float *o = Ft + 3 * (a + " << p << "_link_shape[a]);\n"
        << "      float z[9];\n"
        << "      for (i = 0; i < 3; ++i)\n"
        << "        z[3 * i + 2] = " << p << "_link_shape[a] ? F[3 * i] * u[0] + F[3 * i + 1] * "
        << "u[1] + F[3 * i + 2] * u[2] : F[3 * i + 2];\n";
    o << "      float lever[3] = {0.0f, 0.0f, 0.0f};\n";
    if (any_term(e, joint_term))
      o << "      if (" << p << "_je_link[n] < 0) {\n"
        << "        int k;\n"
        << "        for (k = a; k < " << L << "; ++k) {\n"
        << "          const float *Rk = FR + 9 * (k + 1), *tk = Ft + 3 * (k + 1);\n"
        << "          const float *s = " << p << "_load_moment + 3 * k;\n"
        << "          for (i = 0; i < 3; ++i)\n"
        << "            lever[i] += 0.001f * (" << p << "_load_mass[k] * (tk[i] - o[i]) +\n"
        << "                                  Rk[3 * i] * s[0] + Rk[3 * i + 1] * s[1] + Rk[3 * i + "
           "2] "
           "* s[2]);\n"
        << "        }\n"
        << "      }\n";
    if (any_term(e, lumped_term))
      o << "      if (" << p << "_je_link[n] >= 0) {\n"
        << "        const int k = " << p << "_je_link[n], axis = " << p << "_je_moment[n];\n"
        << "        const float *Rk = FR + 9 * (k + 1), *tk = Ft + 3 * (k + 1);\n"
        << "        for (i = 0; i < 3; ++i)\n"
        << "          lever[i] = axis < 0 ? 0.001f * (tk[i] - o[i]) : Rk[3 * i + axis];\n"
        << "      }\n";
    o << "      r = z[2] * (lever[1] * g[2] - lever[2] * g[1]) + z[5] * (lever[2] * g[0] - "
         "lever[0] * g[2]) +\n"
      << "          z[8] * (lever[0] * g[1] - lever[1] * g[0]);\n"
      << "    }";
  }
  o << "\n    qs[j] += r * " << p << "_je_value[n];\n"
    << "  }\n"
    << "}\n";
}

}  // namespace

std::string export_c_header(const Model& m, const CHeaderOptions& options) {
  const std::string& p = options.prefix;
  if (!is_c_identifier(p))
    throw ConfigError("C export: the prefix '" + p + "' is not a C identifier");
  const Mlp<float>& net = m.net;
  if (net.output_size() != 7)
    throw ConfigError("C export: the network has " + std::to_string(net.output_size()) +
                      " outputs; the C path supports pose networks (7 outputs) only");
  const char* activation = activation_name(net.config().activation);
  if (!activation)
    throw ConfigError("C export: hidden activation " +
                      std::to_string(int(net.config().activation)) +
                      " has no C implementation (supported: relu, tanh)");
  const int joints = m.joints();
  const bool sincos = m.features == InputFeatures::SinCos;
  const std::string P = upper(p);
  int max_width = 0;
  std::string sizes;
  for (const int s : net.config().sizes) {
    max_width = std::max(max_width, s);
    sizes += (sizes.empty() ? "" : "-") + std::to_string(s);
  }

  std::ostringstream o;
  o << "/* " << p << ": a forward-kinematics model calibrated by alcal, as plain C99.\n"
    << " *\n"
    << " * Model: "
    << (m.base ? std::string("hybrid (a network correcting the ") +
                     (m.base->all_dh() ? "DH" : "URDF") + " robot '" + m.base->name() + "')"
               : "plain")
    << ", network " << sizes << " (" << activation
    << "), inputs: " << (sincos ? "sin and cos of the joint angles" : "the joint angles") << ".\n"
    << " * Use:   float pose[7]; " << p << "_predict(q_deg, pose);\n"
    << " *        q_deg: " << joints
    << " joint angles [deg]; pose: x, y, z [mm], qw, qx, qy, qz (qw >= 0).\n"
    << " * float32 arithmetic; no dynamic memory, no global mutable state, only <math.h>.\n"
    << " * Generated by `alcal export`; do not edit. */\n"
    << "#ifndef " << P << "_H\n#define " << P << "_H\n\n#include <math.h>\n\n"
    << "#define " << P << "_JOINTS " << joints << "\n"
    << "#define " << P << "_MAX_WIDTH " << max_width << "\n\n";

  for (int l = 0; l < net.num_layers(); ++l) {
    const auto W = net.W(l);
    const auto b = net.b(l);
    const Eigen::Index cols = W.cols();
    float_array(
        o, p + "_w" + std::to_string(l), W.size(),
        [&](Eigen::Index i) { return W(i / cols, i % cols); },
        "layer " + std::to_string(l) + " weights, " + std::to_string(W.rows()) + " x " +
            std::to_string(cols) + " row-major");
    float_array(
        o, p + "_b" + std::to_string(l), b.size(), [&](Eigen::Index i) { return b[i]; },
        "layer " + std::to_string(l) + " bias");
  }
  const auto vec = [](const Eigen::VectorXd& v) { return [&v](Eigen::Index i) { return v[i]; }; };
  float_array(o, p + "_input_mean", m.input.size(), vec(m.input.mean), "input standardizer: mean");
  float_array(o, p + "_input_std", m.input.size(), vec(m.input.std), "input standardizer: std");
  float_array(o, p + "_output_mean", 7, vec(m.output.mean), "output standardizer: mean");
  float_array(o, p + "_output_std", 7, vec(m.output.std), "output standardizer: std");

  if (m.base) {
    const DhChain& c = *m.base;
    for (const ChainLink& l : c.links())
      if (l.prismatic)
        throw ConfigError("C export: the base robot '" + c.name() +
                          "' has a prismatic joint; the C path computes revolute joints only");
    const int L = c.num_links();
    const auto link = [&](auto get) {
      return [&c, get](Eigen::Index i) { return get(c.links()[i]); };
    };
    const Eigen::Matrix3d& R = c.base().R;
    float_array(
        o, p + "_base_R", 9, [&](Eigen::Index i) { return R(i / 3, i % 3); },
        "base robot: base rotation, row-major");
    float_array(
        o, p + "_base_t", 3, [&](Eigen::Index i) { return c.base().t[i]; },
        "base robot: base translation [mm]");
    float_array(o, p + "_link_a", L, link([](const DhLink& l) { return l.a; }), "DH a [mm]");
    float_array(o, p + "_link_d", L, link([](const DhLink& l) { return l.d; }), "DH d [mm]");
    float_array(o, p + "_link_cos_alpha", L,
                link([](const DhLink& l) { return std::cos(l.alpha); }), "cos(alpha)");
    float_array(o, p + "_link_sin_alpha", L,
                link([](const DhLink& l) { return std::sin(l.alpha); }), "sin(alpha)");
    float_array(o, p + "_link_offset", L, link([](const DhLink& l) { return l.offset; }),
                "theta offset [rad]");
    float_array(o, p + "_link_cos_fixed", L,
                link([](const DhLink& l) { return std::cos(l.offset + l.fixed_value); }),
                "cos(theta) of a fixed link");
    float_array(o, p + "_link_sin_fixed", L,
                link([](const DhLink& l) { return std::sin(l.offset + l.fixed_value); }),
                "sin(theta) of a fixed link");
    o << "/* the active joint moving each link, -1 for a fixed link */\n"
      << "static const signed char " << p << "_link_joint[" << L << "] = {";
    for (int i = 0, j = 0; i < L; ++i) o << (i ? ", " : "") << (c.links()[i].fixed ? -1 : j++);
    o << "};\n";
    if (!c.all_dh()) {  // URDF joints: their fixed origins and axes (the DH numbers unused)
      std::vector<int> shape;
      for (const ChainLink& l : c.links()) shape.push_back(l.shape == LinkShape::Origin);
      int_array(o, "unsigned char", p + "_link_shape", shape,
                "1: a link of origin form (a URDF joint), 0: a DH link");
      float_array(
          o, p + "_link_origin_R", 9 * L,
          [&](Eigen::Index i) {
            return c.links()[std::size_t(i / 9)].origin.R((i % 9) / 3, i % 3);
          },
          "origin links: the origin's rotation, row-major, a link");
      float_array(
          o, p + "_link_origin_t", 3 * L,
          [&](Eigen::Index i) { return c.links()[std::size_t(i / 3)].origin.t[i % 3]; },
          "origin links: the origin's translation [mm]");
      float_array(
          o, p + "_link_axis", 3 * L,
          [&](Eigen::Index i) { return c.links()[std::size_t(i / 3)].axis[i % 3]; },
          "origin links: the joint axis in the origin's frame");
    }
    if (const JointErrors* e = c.joint_errors(); e && !e->terms.empty())
      emit_joint_error_tables(o, p, c, *e);
  }

  // The forward pass: one fully connected layer, y = W x + b, then the activation.
  o << "\nstatic inline void " << p
    << "_layer(const float *w, const float *b, int rows, int cols,\n"
    << "    const float *x, float *y, int hidden)\n{\n"
    << "  int r, c;\n"
    << "  for (r = 0; r < rows; ++r) {\n"
    << "    float s = 0.0f;\n"
    << "    for (c = 0; c < cols; ++c) s += w[r * cols + c] * x[c];\n"
    << "    s += b[r];\n";
  if (net.config().activation == Activation::Relu)
    o << "    y[r] = hidden && s < 0.0f ? 0.0f : s;\n";
  else
    o << "    y[r] = hidden ? tanhf(s) : s;\n";
  o << "  }\n}\n";

  if (m.base) {
    // Rotation matrix (row-major) to a unit quaternion with w >= 0, by Shepperd's method
    // as the library: the largest of 4w², 4x², 4y², 4z² is the pivot.
    o << "\nstatic inline void " << p << "_quaternion(const float *R, float *q)\n{\n"
      << "  const float tr = R[0] + R[4] + R[8];\n"
      << "  const float c[4] = {1.0f + tr, 1.0f + 2.0f * R[0] - tr, 1.0f + 2.0f * R[4] - tr, 1.0f "
         "+ 2.0f * R[8] - tr};\n"
      << "  int k = 0, i;\n"
      << "  float s, n;\n"
      << "  for (i = 1; i < 4; ++i) if (c[i] > c[k]) k = i;\n"
      << "  s = 2.0f * sqrtf(c[k]);\n"
      << "  if (k == 0) {\n"
      << "    q[0] = s / 4; q[1] = (R[7] - R[5]) / s; q[2] = (R[2] - R[6]) / s; q[3] = (R[3] - "
         "R[1]) / s;\n"
      << "  } else if (k == 1) {\n"
      << "    q[0] = (R[7] - R[5]) / s; q[1] = s / 4; q[2] = (R[1] + R[3]) / s; q[3] = (R[2] + "
         "R[6]) / s;\n"
      << "  } else if (k == 2) {\n"
      << "    q[0] = (R[2] - R[6]) / s; q[1] = (R[1] + R[3]) / s; q[2] = s / 4; q[3] = (R[5] + "
         "R[7]) / s;\n"
      << "  } else {\n"
      << "    q[0] = (R[3] - R[1]) / s; q[1] = (R[2] + R[6]) / s; q[2] = (R[5] + R[7]) / s; q[3] = "
         "s / 4;\n"
      << "  }\n"
      << "  n = sqrtf(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);\n"
      << "  if (q[0] < 0.0f) n = -n;\n"
      << "  for (i = 0; i < 4; ++i) q[i] /= n;\n"
      << "}\n";

    // DH forward kinematics: T = base · Π Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i); a link of
    // origin form: T · origin · Rot(axis, theta_i).
    const bool origins = !m.base->all_dh();
    if (origins) emit_origin_step(o, p);
    o << "\n/* The base robot's pose (R row-major, t [mm]) for joint angles q [rad]. */\n"
      << "static inline void " << p << "_base_pose(const float *q, float *R, float *t)\n{\n"
      << "  int i, r;\n"
      << "  for (i = 0; i < 9; ++i) R[i] = " << p << "_base_R[i];\n"
      << "  for (i = 0; i < 3; ++i) t[i] = " << p << "_base_t[i];\n"
      << "  for (i = 0; i < " << m.base->num_links() << "; ++i) {\n"
      << (origins ? "    if (" + p + "_link_shape[i]) {\n      float Rn[9], tn[3];\n      " + p +
                        "_origin_step(R, t, i, q, Rn, tn);\n      for (r = 0; r < 9; ++r) R[r] = "
                        "Rn[r];\n      for (r = 0; r < 3; ++r) t[r] = tn[r];\n      continue;\n"
                        "    }\n"
                  : "")
      << dh_step_start(p) << "      t[r] += " << p << "_link_a[i] * c0 + " << p
      << "_link_d[i] * c2;\n"
      << "      R[3 * r] = c0;\n"
      << "      R[3 * r + 1] = ca * c1 + sa * c2;\n"
      << "      R[3 * r + 2] = ca * c2 - sa * c1;\n"
      << "    }\n"
      << "  }\n"
      << "}\n";
    if (const JointErrors* e = m.base->joint_errors(); e && !e->terms.empty())
      emit_deflection(o, p, *m.base, *e);
  }

  o << "\n/* The pose (x, y, z [mm], qw, qx, qy, qz with qw >= 0) at joint angles q_deg [deg]. */\n"
    << "static inline void " << p << "_predict(const float q_deg[" << P
    << "_JOINTS], float pose[7])\n{\n"
    << "  float a[" << P << "_MAX_WIDTH], b[" << P << "_MAX_WIDTH], q[" << P << "_JOINTS];\n"
    << "  int i;\n"
    << "  for (i = 0; i < " << P << "_JOINTS; ++i) q[i] = q_deg[i] * 0.0174532925199432958f;\n";
  if (sincos)
    o << "  for (i = 0; i < " << P << "_JOINTS; ++i) {\n"
      << "    a[i] = (sinf(q[i]) - " << p << "_input_mean[i]) / " << p << "_input_std[i];\n"
      << "    a[" << P << "_JOINTS + i] = (cosf(q[i]) - " << p << "_input_mean[" << P
      << "_JOINTS + i]) / " << p << "_input_std[" << P << "_JOINTS + i];\n"
      << "  }\n";
  else
    o << "  for (i = 0; i < " << P << "_JOINTS; ++i) a[i] = (q[i] - " << p << "_input_mean[i]) / "
      << p << "_input_std[i];\n";
  const auto& s = net.config().sizes;
  for (int l = 0; l < net.num_layers(); ++l) {
    const bool even = l % 2 == 0;
    o << "  " << p << "_layer(" << p << "_w" << l << ", " << p << "_b" << l << ", " << s[l + 1]
      << ", " << s[l] << ", " << (even ? "a" : "b") << ", " << (even ? "b" : "a") << ", "
      << (l + 1 < net.num_layers()) << ");\n";
  }
  const char* y = net.num_layers() % 2 == 1 ? "b" : "a";
  o << "  for (i = 0; i < 7; ++i) " << y << "[i] = " << y << "[i] * " << p << "_output_std[i] + "
    << p << "_output_mean[i];\n";
  if (!m.base) {
    o << "  {\n"
      << "    float n = sqrtf(" << y << "[3] * " << y << "[3] + " << y << "[4] * " << y << "[4] + "
      << y << "[5] * " << y << "[5] + " << y << "[6] * " << y << "[6]);\n"
      << "    for (i = 0; i < 3; ++i) pose[i] = " << y << "[i];\n"
      << "    if (!(n > 0.0f)) { /* a zero prediction has no direction: the identity */\n"
      << "      pose[3] = 1.0f; pose[4] = pose[5] = pose[6] = 0.0f;\n"
      << "      return;\n"
      << "    }\n"
      << "    if (" << y << "[3] < 0.0f) n = -n;\n"
      << "    for (i = 3; i < 7; ++i) pose[i] = " << y << "[i] / n;\n"
      << "  }\n";
  } else {
    // Hybrid: t = t_base + dt, R = R_base · R(dq) with dq normalized; the base at the angles
    // the joints reach when it has joint errors.
    const bool deflects = m.base->joint_errors() && !m.base->joint_errors()->terms.empty();
    o << "  {\n"
      << "    float Rb[9], tb[3], Rd[9], R[9]" << (deflects ? ", qs[" + P + "_JOINTS]" : "")
      << ";\n"
      << "    const float *d = " << y << ";\n"
      << "    float n = sqrtf(d[3] * d[3] + d[4] * d[4] + d[5] * d[5] + d[6] * d[6]);\n"
      << "    float w = 1.0f, x = 0.0f, y = 0.0f, z = 0.0f;\n"
      << "    int r, c;\n"
      << "    if (n > 0.0f) { w = d[3] / n; x = d[4] / n; y = d[5] / n; z = d[6] / n; }\n"
      << "    Rd[0] = 1 - 2 * (y * y + z * z); Rd[1] = 2 * (x * y - w * z); Rd[2] = 2 * (x * z + w "
         "* y);\n"
      << "    Rd[3] = 2 * (x * y + w * z); Rd[4] = 1 - 2 * (x * x + z * z); Rd[5] = 2 * (y * z - w "
         "* x);\n"
      << "    Rd[6] = 2 * (x * z - w * y); Rd[7] = 2 * (y * z + w * x); Rd[8] = 1 - 2 * (x * x + y "
         "* y);\n"
      << (deflects ? "    " + p + "_deflect(q, qs);\n    " + p + "_base_pose(qs, Rb, tb);\n"
                   : "    " + p + "_base_pose(q, Rb, tb);\n")
      << "    for (r = 0; r < 3; ++r)\n"
      << "      for (c = 0; c < 3; ++c)\n"
      << "        R[3 * r + c] = Rb[3 * r] * Rd[c] + Rb[3 * r + 1] * Rd[3 + c] + Rb[3 * r + 2] * "
         "Rd[6 + c];\n"
      << "    for (i = 0; i < 3; ++i) pose[i] = tb[i] + d[i];\n"
      << "    " << p << "_quaternion(R, pose + 3);\n"
      << "  }\n";
  }
  o << "}\n\n#endif /* " << P << "_H */\n";
  return o.str();
}

}  // namespace alcal
