#include "alcal/io/urdf_robot.hpp"

#include <console_bridge/console.h>
#include <tinyxml2.h>
#include <urdf_parser/urdf_parser.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <locale>
#include <map>
#include <mutex>
#include <set>
#include <sstream>

#include "alcal/core/error.hpp"
#include "alcal/kinematics/joint_errors.hpp"

namespace alcal {
namespace {

constexpr double kMmPerM = 1000.0;

// urdfdom reports through console_bridge; the library never prints, so its messages are
// collected here and become part of the error. console_bridge's handler is global.
class MessageCollector : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR)
      errors += (errors.empty() ? "" : "; ") + text;
  }
  std::string errors;
};
std::mutex console_mutex;

urdf::ModelInterfaceSharedPtr parse_with_urdfdom(const std::string& xml, std::string& errors) {
  const std::lock_guard<std::mutex> lock(console_mutex);
  MessageCollector collector;
  console_bridge::useOutputHandler(&collector);
  urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(xml);
  console_bridge::restorePreviousOutputHandler();
  errors = collector.errors;
  return model;
}

// Line numbers of the <joint> and <link> elements, from our own parse of the XML.
struct Lines {
  const std::string& source;
  std::map<std::string, const tinyxml2::XMLElement*> joints, links;
  std::string at(const tinyxml2::XMLElement* e) const {
    return source + ":" + std::to_string(e ? e->GetLineNum() : 0) + ": ";
  }
  std::string joint(const std::string& name) const {
    const auto it = joints.find(name);
    return at(it == joints.end() ? nullptr : it->second) + "<joint name=\"" + name + "\">";
  }
};

Pose to_pose(const urdf::Pose& p) {
  Pose out;
  const Eigen::Quaterniond q(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z);
  out.R = q.normalized().toRotationMatrix();
  out.t = kMmPerM * Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  return out;
}

bool finite(const urdf::Pose& p) {
  return std::isfinite(p.position.x) && std::isfinite(p.position.y) &&
         std::isfinite(p.position.z) && std::isfinite(p.rotation.x) &&
         std::isfinite(p.rotation.y) && std::isfinite(p.rotation.z) && std::isfinite(p.rotation.w);
}

const char* type_name(int type) {
  switch (type) {
    case urdf::Joint::REVOLUTE:
      return "revolute";
    case urdf::Joint::CONTINUOUS:
      return "continuous";
    case urdf::Joint::PRISMATIC:
      return "prismatic";
    case urdf::Joint::FLOATING:
      return "floating";
    case urdf::Joint::PLANAR:
      return "planar";
    case urdf::Joint::FIXED:
      return "fixed";
    default:
      return "unknown";
  }
}

// Our own checks of every <joint>, before urdfdom's (which names neither line nor value):
// numbers in <origin>, <axis> and <limit> must be finite, and a revolute or prismatic
// joint needs <limit lower=".." upper=".."> (urdfdom would take a missing bound as 0 and
// silently freeze the joint).
void check_joint_elements(const Lines& lines) {
  static const std::map<std::string, std::vector<const char*>> numeric = {
      {"origin", {"xyz", "rpy"}},
      {"axis", {"xyz"}},
      {"limit", {"lower", "upper", "effort", "velocity"}}};
  for (const auto& [name, e] : lines.joints) {
    const std::string joint = "<joint name=\"" + name + "\">";
    for (const auto& [element, attributes] : numeric)
      for (const auto* c = e->FirstChildElement(element.c_str()); c;
           c = c->NextSiblingElement(element.c_str()))
        for (const char* attribute : attributes) {
          const char* text = c->Attribute(attribute);
          if (!text) continue;
          std::istringstream in(text);
          in.imbue(std::locale::classic());
          for (std::string token; in >> token;) {
            char* end = nullptr;
            const double v = std::strtod(token.c_str(), &end);
            if (end != token.c_str() + token.size() || !std::isfinite(v))
              throw ConfigError(lines.at(c) + joint + " <" + element + "> " + attribute + "=\"" +
                                text + "\": '" + token + "' is not a finite number");
          }
        }
    const char* type = e->Attribute("type");
    if (!type || (std::string(type) != "revolute" && std::string(type) != "prismatic")) continue;
    const tinyxml2::XMLElement* limit = e->FirstChildElement("limit");
    if (!limit)
      throw ConfigError(lines.joint(name) + ": a " + type +
                        " joint needs <limit lower=\"..\" upper=\"..\">");
    for (const char* bound : {"lower", "upper"})
      if (!limit->Attribute(bound))
        throw ConfigError(lines.at(limit) + joint + " <limit>: missing attribute '" + bound + "'");
  }
}

std::string find_tip(const urdf::ModelInterface& model, const std::string& base,
                     const std::string& source) {
  std::vector<std::string> leaves;
  std::vector<urdf::LinkConstSharedPtr> todo{model.getLink(base)};
  while (!todo.empty()) {
    const urdf::LinkConstSharedPtr l = todo.back();
    todo.pop_back();
    if (l->child_links.empty()) leaves.push_back(l->name);
    for (const auto& c : l->child_links) todo.push_back(c);
  }
  if (leaves.size() != 1) {
    std::string names;
    for (const auto& n : leaves) names += (names.empty() ? "" : ", ") + n;
    throw ConfigError(source + ": no tip link given and base link '" + base + "' has " +
                      std::to_string(leaves.size()) + " leaf links (" + names + "); name one");
  }
  return leaves.front();
}

}  // namespace

UrdfRobot parse_urdf(const std::string& xml, const std::string& source, const UrdfOptions& o) {
  tinyxml2::XMLDocument doc;
  if (doc.Parse(xml.data(), xml.size()) != tinyxml2::XML_SUCCESS)
    throw ConfigError(source + ":" + std::to_string(doc.ErrorLineNum()) +
                      ": malformed XML: " + doc.ErrorStr());
  const tinyxml2::XMLElement* robot = doc.FirstChildElement("robot");
  if (!robot) throw ConfigError(source + ": not a URDF file: no <robot> element");
  Lines lines{source, {}, {}};
  for (const auto* e = robot->FirstChildElement("joint"); e; e = e->NextSiblingElement("joint"))
    if (e->Attribute("name")) lines.joints[e->Attribute("name")] = e;
  for (const auto* e = robot->FirstChildElement("link"); e; e = e->NextSiblingElement("link"))
    if (e->Attribute("name")) lines.links[e->Attribute("name")] = e;
  check_joint_elements(lines);

  std::string errors;
  const urdf::ModelInterfaceSharedPtr model = parse_with_urdfdom(xml, errors);
  if (!model)
    throw ConfigError(
        source + ": urdfdom rejects the file: " + (errors.empty() ? "no reason given" : errors));

  struct {
    std::string base_link, tip_link;
    std::vector<std::vector<std::string>> joints;
    std::vector<std::vector<Pose>> joint_origins;
  } out{o.base_link, o.tip_link, {}, {}};
  if (out.base_link.empty()) out.base_link = model->getRoot()->name;
  if (!model->getLink(out.base_link))
    throw ConfigError(source + ": base link '" + out.base_link + "' is not a <link> of the file");
  if (out.tip_link.empty()) out.tip_link = find_tip(*model, out.base_link, source);
  if (!model->getLink(out.tip_link))
    throw ConfigError(source + ": tip link '" + out.tip_link + "' is not a <link> of the file");
  if (out.tip_link == out.base_link)
    throw ConfigError(source + ": tip link '" + out.tip_link + "' is the base link");

  // The joints from the tip up to the base.
  std::vector<urdf::JointConstSharedPtr> path;
  std::set<std::string> seen;
  for (urdf::LinkConstSharedPtr l = model->getLink(out.tip_link); l->name != out.base_link;) {
    if (!seen.insert(l->name).second)
      throw ConfigError(lines.at(lines.links.count(l->name) ? lines.links.at(l->name) : nullptr) +
                        "<link name=\"" + l->name +
                        "\">: the joints form a loop through this link");
    if (!l->parent_joint || !l->getParent())
      throw ConfigError(source + ": tip link '" + out.tip_link + "' is not below base link '" +
                        out.base_link + "' (the path up from the tip ends at root link '" +
                        l->name + "')");
    path.push_back(l->parent_joint);
    l = l->getParent();
  }

  // The links' loads: each URDF link's <inertial>, with those of the links hanging off it
  // that are not on the path (at zero joint values), in the frame after the chain link it
  // moves with. Links before the first moving joint carry no joint.
  std::set<std::string> on_path;
  for (const auto& j : path) on_path.insert(j->child_link_name);
  std::vector<LinkLoad> loads;
  const std::function<void(const urdf::Link&, const Pose&, LinkLoad&)> add_load =
      [&](const urdf::Link& link, const Pose& at, LinkLoad& load) {
        if (link.inertial) {
          const urdf::Vector3& c = link.inertial->origin.position;
          const Eigen::Vector3d com = kMmPerM * Eigen::Vector3d(c.x, c.y, c.z);
          if (!(link.inertial->mass >= 0) || !std::isfinite(link.inertial->mass) ||
              !com.allFinite())
            throw ConfigError(
                lines.at(lines.links.count(link.name) ? lines.links.at(link.name) : nullptr) +
                "<link name=\"" + link.name +
                "\"> <inertial>: the mass or the centre of mass is not a finite "
                "number (or the mass is negative)");
          load.mass_kg += link.inertial->mass;
          load.moment_kg_mm += link.inertial->mass * (at.R * com + at.t);
        }
        for (const auto& child : link.child_joints)
          if (!on_path.count(child->child_link_name))
            add_load(*model->getLink(child->child_link_name),
                     at.compose(to_pose(child->parent_to_joint_origin_transform)), load);
      };
  Pose since_moving;  // the current URDF link's frame in the frame after the last moving joint

  std::vector<ChainLink> links;
  std::vector<std::string> pending;  // fixed joints not yet folded
  std::vector<Pose> pending_origins;
  Pose folded;  // their product
  for (auto it = path.rbegin(); it != path.rend(); ++it) {
    const urdf::Joint& j = **it;
    const std::string where = lines.joint(j.name);
    if (!finite(j.parent_to_joint_origin_transform))
      throw ConfigError(where + " <origin>: a value is not finite");
    const Pose origin = to_pose(j.parent_to_joint_origin_transform);
    pending.push_back(j.name);
    pending_origins.push_back(origin);
    folded = folded.compose(origin);
    const urdf::Link& child = *model->getLink(j.child_link_name);
    if (j.type == urdf::Joint::FIXED) {
      since_moving = since_moving.compose(origin);
      if (!loads.empty()) add_load(child, since_moving, loads.back());
      continue;
    }
    if (j.type != urdf::Joint::REVOLUTE && j.type != urdf::Joint::CONTINUOUS &&
        j.type != urdf::Joint::PRISMATIC)
      throw ConfigError(where + ": a " + type_name(j.type) + " joint is on the path from '" +
                        out.base_link + "' to '" + out.tip_link +
                        "'; supported: revolute, continuous, prismatic, fixed");
    const Eigen::Vector3d axis(j.axis.x, j.axis.y, j.axis.z);
    if (!axis.allFinite()) throw ConfigError(where + " <axis>: a value is not finite");
    if (!(axis.norm() > 1e-12)) throw ConfigError(where + " <axis>: the axis is zero");
    const bool prismatic = j.type == urdf::Joint::PRISMATIC;
    double lo = o.continuous_min, hi = o.continuous_max;
    if (j.type != urdf::Joint::CONTINUOUS) {
      if (!j.limits) throw ConfigError(where + ": no <limit>");
      const double scale = prismatic ? kMmPerM : 1.0;
      lo = scale * j.limits->lower, hi = scale * j.limits->upper;
      if (!std::isfinite(lo) || !std::isfinite(hi))
        throw ConfigError(where + " <limit>: a bound is not finite");
      if (!(lo <= hi))
        throw ConfigError(where + " <limit>: lower " + std::to_string(j.limits->lower) +
                          " > upper " + std::to_string(j.limits->upper));
    }
    links.push_back(joint_link(folded, axis, lo, hi, prismatic));
    since_moving = {};
    loads.emplace_back();
    add_load(child, since_moving, loads.back());
    out.joints.push_back(std::move(pending));
    out.joint_origins.push_back(std::move(pending_origins));
    pending.clear(), pending_origins.clear();
    folded = {};
  }
  if (links.empty())
    throw ConfigError(source + ": no revolute, continuous or prismatic joint between '" +
                      out.base_link + "' and '" + out.tip_link + "'");
  if (!pending.empty()) {
    links.push_back(fixed_link(folded));
    out.joints.push_back(std::move(pending));
    out.joint_origins.push_back(std::move(pending_origins));
  }
  // Every moving link took its load; a tool link's folded children went to the last one.
  for (std::size_t i = 0, moving = 0; i < links.size(); ++i)
    if (!links[i].fixed) {
      links[i].mass_kg = loads[moving].mass_kg;
      links[i].moment_kg_mm = loads[moving++].moment_kg_mm;
    }
  try {
    return UrdfRobot{SerialChain(std::move(links), Pose{}, model->getName()),
                     source,
                     xml,
                     out.base_link,
                     out.tip_link,
                     std::move(out.joints),
                     std::move(out.joint_origins)};
  } catch (const ConfigError& e) {
    throw ConfigError(source + ": " + e.what());
  }
}

UrdfRobot load_urdf(const std::string& path, const UrdfOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot open the URDF file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_urdf(ss.str(), path, options);
}

namespace {
std::string numbers(const Eigen::Vector3d& v) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "%.17g %.17g %.17g", v[0], v[1], v[2]);
  return buf;
}

Pose axis_motion(const ChainLink& l, double v) {
  Pose M;
  const Eigen::Vector3d axis = l.axis.normalized();
  if (l.prismatic)
    M.t = v * axis;
  else
    M.R = Eigen::AngleAxisd(v, axis).toRotationMatrix();
  return M;
}
}  // namespace

std::string urdf_with_chain(const UrdfRobot& robot, const SerialChain& calibrated) {
  if (calibrated.joint_errors())
    throw ConfigError(
        "urdf_with_chain: a URDF cannot hold joint errors (compliance or harmonics); "
        "identify the geometry alone for a URDF file");
  const auto& nominal = robot.chain.links();
  const auto& links = calibrated.links();
  if (links.size() != nominal.size())
    throw ConfigError("urdf_with_chain: the calibrated chain has " + std::to_string(links.size()) +
                      " links, the URDF chain of " + robot.source + " " +
                      std::to_string(nominal.size()));
  tinyxml2::XMLDocument doc;
  if (doc.Parse(robot.xml.data(), robot.xml.size()) != tinyxml2::XML_SUCCESS)
    throw ConfigError(robot.source + ": malformed XML: " + doc.ErrorStr());
  std::map<std::string, tinyxml2::XMLElement*> joints;
  for (auto* e = doc.FirstChildElement("robot")->FirstChildElement("joint"); e;
       e = e->NextSiblingElement("joint"))
    if (e->Attribute("name")) joints[e->Attribute("name")] = e;

  for (std::size_t k = 0; k < links.size(); ++k) {
    const ChainLink& l = links[k];
    if (l.shape != LinkShape::Origin || l.fixed != nominal[k].fixed ||
        l.prismatic != nominal[k].prismatic)
      throw ConfigError("urdf_with_chain: link " + std::to_string(k) +
                        " of the calibrated chain does not match " + robot.source);
    // The folded fixed joints before the last one keep their origins; the last joint
    // takes the rest: new origin (with the joint offset turned into it, URDF has none).
    Pose before;
    for (std::size_t f = 0; f + 1 < robot.joint_origins[k].size(); ++f)
      before = before.compose(robot.joint_origins[k][f]);
    const Pose whole = l.origin.compose(axis_motion(l, l.offset + (l.fixed ? l.fixed_value : 0.0)));
    const Pose last = before.inverse().compose(whole);
    tinyxml2::XMLElement* joint = joints.at(robot.joints[k].back());
    tinyxml2::XMLElement* origin = joint->FirstChildElement("origin");
    if (!origin) origin = joint->InsertFirstChild(doc.NewElement("origin"))->ToElement();
    origin->SetAttribute("xyz", numbers(last.t / kMmPerM).c_str());
    origin->SetAttribute("rpy", numbers(rpy_from_rotation(last.R)).c_str());
  }
  tinyxml2::XMLPrinter printer;
  doc.Print(&printer);
  return std::string(printer.CStr(),
                     std::size_t(printer.CStrSize() > 0 ? printer.CStrSize() - 1 : 0));
}

}  // namespace alcal
