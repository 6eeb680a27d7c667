#include "alcal/io/scenario_file.hpp"

#include <filesystem>
#include <set>

#include "alcal/core/atomic_file.hpp"
#include "alcal/io/robot_file.hpp"
#include "alcal/io/sensor_cell_file.hpp"
#include "alcal/io/urdf_robot.hpp"
#include "toml_document.hpp"

namespace alcal {

namespace {

const toml::table* section(const TomlReader& r, const toml::table& root, const char* name,
                           const std::set<std::string>& fields) {
  const toml::node* n = root.get(name);
  if (!n) return nullptr;
  const toml::table* t = n->as_table();
  if (!t) r.fail(*n, std::string("'") + name + "' must be a table");
  for (auto&& [k, v] : *t)
    if (!fields.count(std::string(k.str())))
      r.fail(v, std::string("[") + name + "]: unknown field '" + std::string(k.str()) + "'");
  return t;
}

}  // namespace

Scenario parse_scenario(const std::string& text, const std::string& source,
                        const std::string& directory) {
  const toml::table root = parse_toml(text, source);
  const TomlReader r{source};
  static const std::set<std::string> known = {"name", "robot",        "base_link", "tip_link",
                                              "seed", "perturbation", "errors",    "noise",
                                              "cell", "sensor"};
  for (auto&& [k, v] : root)
    if (!known.count(std::string(k.str())))
      r.fail(v, "unknown field '" + std::string(k.str()) + "'");
  const std::string robot = r.string(root, "robot", "");
  // A URDF robot's chain: base_link and tip_link (defaults: the root and the only leaf).
  const UrdfOptions links{.base_link = r.string(root, "base_link", ""),
                          .tip_link = r.string(root, "tip_link", "")};
  const bool urdf = robot.size() >= 5 && robot.compare(robot.size() - 5, 5, ".urdf") == 0;
  if (!urdf && (root.get("base_link") || root.get("tip_link")))
    r.fail(*(root.get("base_link") ? root.get("base_link") : root.get("tip_link")),
           "base_link and tip_link choose the chain of a URDF robot; 'robot' is not a .urdf file");
  DhChain nominal = default_robot();
  if (!robot.empty()) {
    const std::filesystem::path p = std::filesystem::path(robot).is_absolute()
                                        ? std::filesystem::path(robot)
                                        : std::filesystem::path(directory) / robot;
    try {
      nominal = urdf ? load_urdf(p.string(), links).chain : load_robot(p.string());
    } catch (const std::exception& e) {
      r.fail(*root.get("robot"), std::string("field 'robot': ") + e.what());
    }
  }
  Scenario s{r.string(root, "name", std::filesystem::path(source).stem().string()),
             std::move(nominal),
             {},
             {},
             {},
             1,
             std::nullopt,
             {}};
  s.seed = r.integer<std::uint64_t>(root, "seed", 1, 0);
  if (const toml::table* t =
          section(r, root, "perturbation", {"a_mm", "d_mm", "alpha_deg", "offset_deg"})) {
    s.perturbation.a_mm = r.number(*t, "a_mm", 0);
    s.perturbation.d_mm = r.number(*t, "d_mm", 0);
    s.perturbation.alpha_deg = r.number(*t, "alpha_deg", 0);
    s.perturbation.offset_deg = r.number(*t, "offset_deg", 0);
  }
  if (const toml::table* t = section(r, root, "errors",
                                     {"compliance_deg_per_nm", "link_mass_kg", "gravity",
                                      "encoder_deg", "encoder_harmonics", "backlash_deg"})) {
    NonGeometricErrors& e = s.errors;
    e.compliance_deg_per_nm = r.number(*t, "compliance_deg_per_nm", 0);
    e.encoder_deg = r.number(*t, "encoder_deg", 0);
    e.encoder_harmonics = r.integer<int>(*t, "encoder_harmonics", e.encoder_harmonics, 1);
    e.backlash_deg = r.number(*t, "backlash_deg", 0);
    if (const toml::node* n = t->get("link_mass_kg")) {
      if (const toml::array* a = n->as_array()) {
        for (const auto& m : *a) {
          const auto v = m.value<double>();
          if (!(m.is_integer() || m.is_floating_point()) || !v || !std::isfinite(*v) || *v < 0)
            r.fail(*n, "field 'link_mass_kg': every mass must be a finite number >= 0");
          e.link_mass_kg.push_back(*v);
        }
        if (int(e.link_mass_kg.size()) != s.nominal.num_links())
          r.fail(*n, "field 'link_mass_kg' has " + std::to_string(e.link_mass_kg.size()) +
                         " values; the robot has " + std::to_string(s.nominal.num_links()) +
                         " links");
      } else {
        e.link_mass_kg_each = r.number(*t, "link_mass_kg", 0);
      }
    }
    if (const toml::node* n = t->get("gravity")) {
      const toml::array* a = n->as_array();
      if (!a || a->size() != 3) r.fail(*n, "field 'gravity' must be an array of 3 numbers [m/s^2]");
      for (int i = 0; i < 3; ++i) {
        const auto v = (*a)[std::size_t(i)].value<double>();
        if (!v || !std::isfinite(*v))
          r.fail(*n, "field 'gravity' must be an array of 3 finite numbers");
        e.gravity[i] = *v;
      }
    }
    if (e.encoder_harmonics > 16)
      r.fail(*t->get("encoder_harmonics"), "field 'encoder_harmonics' must be <= 16");
  }
  if (const toml::table* t = section(r, root, "noise", {"position_mm", "rotation_deg"})) {
    s.noise.position_mm = r.number(*t, "position_mm", 0);
    s.noise.rotation_deg = r.number(*t, "rotation_deg", 0);
  }
  s.sensor.isotropic = s.noise;
  const std::string cell = r.string(root, "cell", "");
  if (!cell.empty()) {
    const std::filesystem::path p = std::filesystem::path(cell).is_absolute()
                                        ? std::filesystem::path(cell)
                                        : std::filesystem::path(directory) / cell;
    try {
      s.cell = load_sensor_cell(p.string());
    } catch (const std::exception& e) {
      r.fail(*root.get("cell"), std::string("field 'cell': ") + e.what());
    }
  }
  if (const toml::table* t = section(r, root, "sensor",
                                     {"along_mm", "along_mm_per_m", "across_mm_per_m",
                                      "lost_fraction", "gross_fraction", "gross_mm"})) {
    if (!s.cell) r.fail(*root.get("sensor"), "[sensor] describes the sensor of a 'cell'; give one");
    SensorNoise& n = s.sensor;
    n.along_mm = r.number(*t, "along_mm", 0);
    n.along_mm_per_m = r.number(*t, "along_mm_per_m", 0);
    n.across_mm_per_m = r.number(*t, "across_mm_per_m", 0);
    n.lost_fraction = r.number(*t, "lost_fraction", 0);
    n.gross_fraction = r.number(*t, "gross_fraction", 0);
    n.gross_mm = r.number(*t, "gross_mm", 0);
    try {
      n.validate();
    } catch (const ConfigError& e) {
      r.fail(*root.get("sensor"), std::string("[sensor]: ") + e.what());
    }
  }
  return s;
}

Scenario load_scenario(const std::string& path) {
  return parse_scenario(read_file(path), path, std::filesystem::path(path).parent_path().string());
}

}  // namespace alcal
