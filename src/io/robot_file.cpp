#include "alcal/io/robot_file.hpp"

#include <toml++/toml.h>

#include <cmath>
#include <cstdio>
#include <optional>

#include "alcal/core/atomic_file.hpp"
#include "alcal/core/error.hpp"
#include "alcal/core/units.hpp"
#include "alcal/io/exact_number.hpp"
#include "alcal/kinematics/joint_errors.hpp"
#include "toml_document.hpp"

namespace alcal {
namespace {

struct Context {
  const std::string& source;
  std::string where(const toml::node& n) const {
    return source + ":" + std::to_string(n.source().begin.line) + ": ";
  }
};

double number(const Context& ctx, const toml::table& t, const std::string& key,
              const std::string& owner, bool* present = nullptr) {
  const toml::node* n = t.get(key);
  if (present) *present = n != nullptr;
  if (!n) {
    if (present != nullptr) return 0;
    throw ConfigError(ctx.where(t) + owner + ": missing field '" + key + "'");
  }
  std::optional<double> v = n->value<double>();
  if (!v || !(n->is_floating_point() || n->is_integer()))
    throw ConfigError(ctx.where(*n) + owner + ": field '" + key + "' must be a number");
  if (!std::isfinite(*v))
    throw ConfigError(ctx.where(*n) + owner + ": field '" + key + "' must be finite");
  return *v;
}

Pose parse_base(const Context& ctx, const toml::node& node) {
  const toml::array* rows = node.as_array();
  auto bad = [&](const std::string& why) {
    return ConfigError(ctx.where(node) + "field 'base': " + why);
  };
  if (!rows || rows->size() != 4) throw bad("must be a 4x4 array of numbers");
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r) {
    const toml::array* row = (*rows)[r].as_array();
    if (!row || row->size() != 4) throw bad("row " + std::to_string(r) + " must have 4 numbers");
    for (int c = 0; c < 4; ++c) {
      std::optional<double> v = (*row)[c].value<double>();
      if (!v || !std::isfinite(*v))
        throw bad("row " + std::to_string(r) + ", column " + std::to_string(c) +
                  " must be a finite number");
      M(r, c) = *v;
    }
  }
  Pose p;
  p.R = M.topLeftCorner<3, 3>();
  p.t = M.topRightCorner<3, 1>();
  if ((p.R.transpose() * p.R - Eigen::Matrix3d::Identity()).norm() > 1e-6 ||
      p.R.determinant() < 0 || M.row(3).cwiseAbs().sum() != 1.0 || M(3, 3) != 1.0)
    throw bad("must be a rigid transform (orthonormal rotation, last row 0 0 0 1)");
  return p;
}

// Three finite numbers, or ConfigError naming `field` (its owner's prefix) and `unit`.
Eigen::Vector3d parse_vector3(const Context& ctx, const toml::node& node, const std::string& field,
                              const std::string& unit) {
  const toml::array* a = node.as_array();
  Eigen::Vector3d g;
  for (int k = 0; a && a->size() == 3 && k < 3; ++k) {
    std::optional<double> v = (*a)[std::size_t(k)].value<double>();
    if (!v || !std::isfinite(*v)) break;
    g[k] = *v;
    if (k == 2) return g;
  }
  throw ConfigError(ctx.where(node) + field + ": must be 3 finite numbers [" + unit + "]");
}

Eigen::Vector3d parse_gravity(const Context& ctx, const toml::node& node) {
  return parse_vector3(ctx, node, "field 'gravity'", "m/s^2");
}

std::string vector3_text(const Eigen::Vector3d& v) {
  return "[" + exact_number(v[0]) + ", " + exact_number(v[1]) + ", " + exact_number(v[2]) + "]";
}

// [joint_errors]: the shape, then one [[joint_errors.term]] per term, named and in order.
std::shared_ptr<const JointErrors> parse_joint_errors(const Context& ctx, const toml::node& node,
                                                      const DhChain& chain) {
  const toml::table* t = node.as_table();
  if (!t) throw ConfigError(ctx.where(node) + "field 'joint_errors' must be a table");
  for (auto&& [key, value] : *t) {
    const std::string k(key.str());
    if (k != "compliance" && k != "harmonics" && k != "term" && k != "payload_kg" &&
        k != "payload_com_mm" && k != "gear_harmonics" && k != "gear_ratios")
      throw ConfigError(ctx.where(value) + "joint_errors: unknown field '" + k + "'");
  }
  JointErrorShape shape;
  if (const toml::node* n = t->get("compliance")) {
    if (!n->is_string())
      throw ConfigError(ctx.where(*n) + "joint_errors: field 'compliance' must be a string");
    try {
      shape.compliance = compliance_form_from_string(*n->value<std::string>());
    } catch (const ConfigError& e) {
      throw ConfigError(ctx.where(*n) + "joint_errors: " + e.what());
    }
  }
  if (const toml::node* n = t->get("harmonics")) {
    if (!n->is_integer() || *n->value<std::int64_t>() < 0 || *n->value<std::int64_t>() > 16)
      throw ConfigError(ctx.where(*n) +
                        "joint_errors: field 'harmonics' must be an integer in [0, 16]");
    shape.harmonics = int(*n->value<std::int64_t>());
  }
  if (const toml::node* n = t->get("gear_harmonics")) {
    if (!n->is_integer() || *n->value<std::int64_t>() < 0 || *n->value<std::int64_t>() > 16)
      throw ConfigError(ctx.where(*n) +
                        "joint_errors: field 'gear_harmonics' must be an integer in [0, 16]");
    shape.gear_harmonics = int(*n->value<std::int64_t>());
  }
  if (const toml::node* n = t->get("gear_ratios")) {
    const toml::array* ratios = n->as_array();
    if (!ratios)
      throw ConfigError(ctx.where(*n) + "joint_errors: field 'gear_ratios' must be an array");
    for (const toml::node& ratio : *ratios) {
      const std::optional<double> v = ratio.value<double>();
      if (!v) throw ConfigError(ctx.where(ratio) + "joint_errors: gear_ratios: not a number");
      shape.gear_ratios.push_back(*v);
    }
  }
  bool has_payload = false;
  shape.payload_kg = number(ctx, *t, "payload_kg", "joint_errors", &has_payload);
  if (const toml::node* n = t->get("payload_com_mm"))
    shape.payload_com_mm = parse_vector3(ctx, *n, "joint_errors: field 'payload_com_mm'", "mm");
  JointErrors e;
  try {
    shape.validate();
    e = zero_joint_errors(chain, shape);
  } catch (const FieldError& err) {
    throw ConfigError(ctx.where(node) + "joint_errors: field '" + err.field() + "'" + err.detail());
  } catch (const ConfigError& err) {
    throw ConfigError(ctx.where(node) + "joint_errors: " + err.what());
  }
  const toml::node* terms_node = t->get("term");
  const toml::array* terms = terms_node ? terms_node->as_array() : nullptr;
  const std::size_t given = terms ? terms->size() : 0;
  if (given != e.terms.size())
    throw ConfigError(ctx.where(terms_node ? *terms_node : node) + "joint_errors: " +
                      std::to_string(given) + " [[joint_errors.term]] tables; compliance '" +
                      to_string(shape.compliance) + "' with " + std::to_string(shape.harmonics) +
                      " harmonics has " + std::to_string(e.terms.size()) + " on this robot");
  for (std::size_t p = 0; p < given; ++p) {
    const toml::table* term = (*terms)[p].as_table();
    const std::string owner = "joint_errors.term " + std::to_string(p);
    if (!term) throw ConfigError(ctx.where((*terms)[p]) + owner + ": must be a table");
    const toml::node* name = term->get("name");
    if (!name || name->value<std::string>() != term_name(e.terms[p]))
      throw ConfigError(ctx.where(name ? *name : *term) + owner + ": field 'name' must be '" +
                        term_name(e.terms[p]) + "'");
    e.values[Eigen::Index(p)] = number(ctx, *term, "value", owner);
    bool has_std = false;
    const double sd = number(ctx, *term, "std", owner, &has_std);
    if (has_std) {
      if (e.std.size() == 0) e.std = Eigen::VectorXd::Zero(e.values.size());
      e.std[Eigen::Index(p)] = sd;
    }
  }
  return std::make_shared<const JointErrors>(std::move(e));
}

}  // namespace

DhChain parse_robot(const std::string& text, const std::string& source) {
  const toml::table root = parse_toml(text, source);
  const Context ctx{source};
  std::string name = "robot";
  if (const toml::node* n = root.get("name")) {
    if (!n->is_string()) throw ConfigError(ctx.where(*n) + "field 'name' must be a string");
    name = *n->value<std::string>();
  }
  Pose base;
  if (const toml::node* n = root.get("base")) base = parse_base(ctx, *n);
  const toml::node* links_node = root.get("link");
  const toml::array* links = links_node ? links_node->as_array() : nullptr;
  if (!links || links->empty())
    throw ConfigError(source + ": no [[link]] tables (a robot needs at least one link)");
  std::vector<DhLink> out;
  for (std::size_t i = 0; i < links->size(); ++i) {
    const std::string owner = "link " + std::to_string(i);
    const toml::table* t = (*links)[i].as_table();
    if (!t) throw ConfigError(ctx.where((*links)[i]) + owner + ": must be a table");
    for (auto&& [key, value] : *t) {
      const std::string k(key.str());
      if (k != "a" && k != "d" && k != "alpha" && k != "offset" && k != "fixed" && k != "min" &&
          k != "max" && k != "mass_kg" && k != "com_mm")
        throw ConfigError(ctx.where(value) + owner + ": unknown field '" + k + "'");
    }
    DhLink l;
    l.a = number(ctx, *t, "a", owner);
    l.d = number(ctx, *t, "d", owner);
    l.alpha = number(ctx, *t, "alpha", owner) * kDeg;
    l.offset = number(ctx, *t, "offset", owner) * kDeg;
    bool has_fixed = false, has_min = false, has_max = false;
    const double fixed = number(ctx, *t, "fixed", owner, &has_fixed);
    const double lo = number(ctx, *t, "min", owner, &has_min);
    const double hi = number(ctx, *t, "max", owner, &has_max);
    if (has_fixed && (has_min || has_max))
      throw ConfigError(ctx.where(*t) + owner + ": give either 'fixed' or 'min'/'max', not both");
    if (!has_fixed && !(has_min && has_max))
      throw ConfigError(ctx.where(*t) + owner + ": missing field '" +
                        std::string(has_min ? "max" : "min") +
                        "' (an active joint needs min and max; a fixed link needs 'fixed')");
    if (has_fixed) {
      l.fixed = true;
      l.fixed_value = fixed * kDeg;
    } else {
      if (lo > hi)
        throw ConfigError(ctx.where(*t) + owner + ": min (" + std::to_string(lo) + ") > max (" +
                          std::to_string(hi) + ")");
      l.min = lo * kDeg;
      l.max = hi * kDeg;
    }
    bool has_mass = false;
    l.mass_kg = number(ctx, *t, "mass_kg", owner, &has_mass);
    if (!(l.mass_kg >= 0))
      throw ConfigError(ctx.where(*t->get("mass_kg")) + owner + ": field 'mass_kg' must be >= 0");
    if (const toml::node* n = t->get("com_mm")) {
      if (!has_mass) throw ConfigError(ctx.where(*n) + owner + ": field 'com_mm' needs 'mass_kg'");
      l.moment_kg_mm = l.mass_kg * parse_vector3(ctx, *n, owner + ": field 'com_mm'", "mm");
    }
    out.push_back(l);
  }
  bool any_active = false;
  for (const DhLink& l : out) any_active |= !l.fixed;
  if (!any_active) throw ConfigError(source + ": no active joint (every link is 'fixed')");
  DhChain chain(std::move(out), base, name);
  if (const toml::node* n = root.get("gravity")) chain = chain.with_gravity(parse_gravity(ctx, *n));
  if (const toml::node* n = root.get("joint_errors"))
    chain = chain.with_joint_errors(parse_joint_errors(ctx, *n, chain));
  return chain;
}

DhChain load_robot(const std::string& path) { return parse_robot(read_file(path), path); }

DhChain default_robot() { return parse_robot(default_robot_toml(), "<embedded icub_right_arm>"); }

std::string robot_to_toml(const DhChain& chain) {
  if (!chain.all_dh())
    throw ConfigError("robot '" + chain.name() +
                      "' has URDF joints, which a DH robot file cannot hold; write it as URDF");
  std::string s = "# Written by alcal. Lengths in mm, angles in degrees.\n";
  s += "name = \"" + chain.name() + "\"\n";
  const Pose& B = chain.base();
  if (!B.R.isIdentity(0) || !B.t.isZero(0)) {
    s += "base = [";
    for (int r = 0; r < 4; ++r) {
      s += r ? ", [" : "[";
      for (int c = 0; c < 4; ++c) {
        const double v = r < 3 ? (c < 3 ? B.R(r, c) : B.t[r]) : (c < 3 ? 0.0 : 1.0);
        s += (c ? ", " : "") + exact_number(v);
      }
      s += "]";
    }
    s += "]\n";
  }
  const Eigen::Vector3d& g = chain.gravity();
  if (g != Eigen::Vector3d(0, 0, -9.81))
    s += "gravity = [" + exact_number(g[0]) + ", " + exact_number(g[1]) + ", " +
         exact_number(g[2]) + "]   # m/s^2\n";
  for (const DhLink& l : chain.links()) {
    s += "\n[[link]]\n";
    s += "a = " + exact_number(l.a) + "\nd = " + exact_number(l.d) +
         "\nalpha = " + exact_number(l.alpha / kDeg) +
         "\noffset = " + exact_number(l.offset / kDeg) + "\n";
    if (l.fixed)
      s += "fixed = " + exact_number(l.fixed_value / kDeg) + "\n";
    else
      s += "min = " + exact_number(l.min / kDeg) + "\nmax = " + exact_number(l.max / kDeg) + "\n";
    if (l.mass_kg > 0)
      s += "mass_kg = " + exact_number(l.mass_kg) +
           "\ncom_mm = " + vector3_text(l.moment_kg_mm / l.mass_kg) +
           "   # in the frame after the link\n";
  }
  if (const JointErrors* e = chain.joint_errors()) {
    s += "\n# What the joints deflect beyond the table: q* = q + sum of value x term.\n";
    s += "[joint_errors]\ncompliance = \"" + to_string(e->shape.compliance) +
         "\"\nharmonics = " + std::to_string(e->shape.harmonics) + "\n";
    if (e->shape.gear_harmonics > 0) {
      s += "gear_harmonics = " + std::to_string(e->shape.gear_harmonics) + "\ngear_ratios = [";
      for (std::size_t j = 0; j < e->shape.gear_ratios.size(); ++j)
        s += (j ? ", " : "") + exact_number(e->shape.gear_ratios[j]);
      s += "]   # the motor turns N times per joint turn; 0: not known\n";
    }
    if (e->shape.payload_kg > 0)
      s += "payload_kg = " + exact_number(e->shape.payload_kg) +
           "\npayload_com_mm = " + vector3_text(e->shape.payload_com_mm) +
           "   # in the tip frame\n";
    for (std::size_t p = 0; p < e->terms.size(); ++p)
      s += "\n[[joint_errors.term]]\nname = \"" + term_name(e->terms[p]) +
           "\"\nvalue = " + exact_number(e->values[Eigen::Index(p)]) + "   # " +
           term_unit(e->terms[p]) + "\n" +
           (e->std.size() == e->values.size()
                ? "std = " + exact_number(e->std[Eigen::Index(p)]) + "   # its standard deviation\n"
                : "");
  }
  return s;
}

}  // namespace alcal
