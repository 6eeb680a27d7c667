#include "alcal/io/sensor_cell_file.hpp"

#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>

#include "alcal/core/atomic_file.hpp"
#include "alcal/io/exact_number.hpp"
#include "toml_document.hpp"

namespace alcal {

namespace {

struct CellReader {
  TomlReader r;

  void only_keys(const toml::table& t, std::initializer_list<const char*> keys,
                 const char* what) const {
    for (const auto& [k, v] : t) {
      bool ok = false;
      for (const char* key : keys) ok |= k.str() == key;
      if (!ok) r.fail(v, std::string("unknown field '") + std::string(k.str()) + "' in " + what);
    }
  }
  template <int N>
  Eigen::Matrix<double, N, 1> vector(const toml::table& t, const char* key,
                                     const Eigen::Matrix<double, N, 1>& fallback) const {
    const toml::node* n = t.get(key);
    if (!n) return fallback;
    const toml::array* a = n->as_array();
    if (!a || a->size() != std::size_t(N))
      r.fail(*n, std::string("field '") + key + "' must be an array of " + std::to_string(N) +
                     " numbers");
    Eigen::Matrix<double, N, 1> v;
    for (int i = 0; i < N; ++i) {
      const toml::node& e = *a->get(std::size_t(i));
      if (!(e.is_integer() || e.is_floating_point()))
        r.fail(*n, std::string("field '") + key + "' must contain numbers only");
      v[i] = e.is_integer() ? double(e.value<std::int64_t>().value()) : e.value<double>().value();
      if (!std::isfinite(v[i])) r.fail(*n, std::string("field '") + key + "' must be finite");
    }
    return v;
  }
  Eigen::Matrix3d rotation(const toml::table& t) const {
    const Eigen::Vector4d q = vector<4>(t, "quat_wxyz", Eigen::Vector4d(1, 0, 0, 0));
    if (!(q.norm() > 1e-9)) r.fail(*t.get("quat_wxyz"), "field 'quat_wxyz' has zero length");
    return rotation_from_quaternion(q / q.norm());
  }
  BlockState state(const toml::table& t) const {
    const std::string s = r.string(t, "state", "unknown");
    if (s == "known") return BlockState::Known;
    if (s == "unknown") return BlockState::Unknown;
    if (s == "prior") return BlockState::Prior;
    r.fail(*t.get("state"), "field 'state' = '" + s + "'; expected known, unknown or prior");
  }
  // What identification wrote: the outcome and the standard deviations (read back so that
  // a written cell round-trips).
  BlockOutcome outcome(const toml::table& t, Eigen::Vector3d& std_mm,
                       Eigen::Vector3d& std_deg) const {
    std_mm = vector<3>(t, "std_mm", Eigen::Vector3d::Zero());
    std_deg = vector<3>(t, "std_deg", Eigen::Vector3d::Zero());
    const std::string o = r.string(t, "identification", "given");
    if (o == "given") return BlockOutcome::Given;
    if (o == "identified") return BlockOutcome::Identified;
    if (o == "unidentifiable") return BlockOutcome::Unidentifiable;
    r.fail(*t.get("identification"),
           "field 'identification' = '" + o + "'; expected identified, unidentifiable or given");
  }
  const toml::table& table(const toml::node& n, const char* what) const {
    const toml::table* t = n.as_table();
    if (!t) r.fail(n, std::string(what) + " must be a table");
    return *t;
  }
};

template <class V>
std::string array(const V& v) {
  std::string s = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) s += (i ? ", " : "") + exact_number(v[i]);
  return s + "]";
}
const char* outcome_name(BlockOutcome o) {
  switch (o) {
    case BlockOutcome::Identified:
      return "identified";
    case BlockOutcome::Unidentifiable:
      return "unidentifiable";
    default:
      return "given";
  }
}

}  // namespace

SensorCell parse_sensor_cell(const std::string& text, const std::string& source) {
  const toml::table doc = parse_toml(text, source);
  const CellReader c{{source}};
  SensorCell cell;
  for (const auto& [k, v] : doc)
    if (k.str() != "sensor" && k.str() != "target" && k.str() != "gravity_frame" &&
        k.str() != "gravity" && k.str() != "gravity_station")
      c.r.fail(v, "unknown table or field '" + std::string(k.str()) +
                      "' (expected [sensor], [[target]], gravity_frame, gravity, gravity_station)");
  const std::string frame = c.r.string(doc, "gravity_frame", "base");
  if (frame != "base" && frame != "sensor")
    c.r.fail(*doc.get("gravity_frame"),
             "field 'gravity_frame' = '" + frame + "'; expected base or sensor");
  if (frame == "sensor") {
    cell.gravity_in_sensor = c.vector<3>(doc, "gravity", Eigen::Vector3d(0, 0, -9.81));
    cell.gravity_station = c.r.integer<int>(doc, "gravity_station", -1, 0);
  } else {
    for (const char* key : {"gravity", "gravity_station"})
      if (const toml::node* n = doc.get(key))
        c.r.fail(*n, std::string("field '") + key +
                         "' needs gravity_frame = \"sensor\" (gravity in the base frame is the "
                         "robot's: its file's gravity key or --gravity)");
  }
  std::vector<const toml::table*> sensors, targets;
  if (const toml::node* s = doc.get("sensor")) {
    if (const toml::array* a = s->as_array())
      for (const auto& e : *a) sensors.push_back(&c.table(e, "each [[sensor]]"));
    else
      sensors.push_back(&c.table(*s, "[sensor]"));
  }
  if (const toml::node* t = doc.get("target")) {
    const toml::array* a = t->as_array();
    if (!a) c.r.fail(*t, "targets are [[target]] tables");
    for (const auto& e : *a) targets.push_back(&c.table(e, "each [[target]]"));
  }
  std::set<int> seen;
  for (const toml::table* t : sensors) {
    c.only_keys(
        *t,
        {"station", "xyz_mm", "quat_wxyz", "state", "sigma_mm", "sigma_deg", "std_mm", "std_deg",
         "identification", "noise_along_mm", "noise_along_mm_per_m", "noise_across_mm_per_m"},
        "[sensor]");
    SensorStation s;
    s.station = c.r.integer<int>(*t, "station", 0, 0);
    if (!seen.insert(s.station).second)
      c.r.fail(*t, "station " + std::to_string(s.station) + " is given twice");
    s.base_from_sensor.t = c.vector<3>(*t, "xyz_mm", Eigen::Vector3d::Zero());
    s.base_from_sensor.R = c.rotation(*t);
    s.state = c.state(*t);
    s.sigma_mm = c.r.number(*t, "sigma_mm", 0);
    s.sigma_deg = c.r.number(*t, "sigma_deg", 0);
    s.outcome = c.outcome(*t, s.std_mm, s.std_deg);
    s.noise.along_mm = c.r.number(*t, "noise_along_mm", 0);
    s.noise.along_mm_per_m = c.r.number(*t, "noise_along_mm_per_m", 0);
    s.noise.across_mm_per_m = c.r.number(*t, "noise_across_mm_per_m", 0);
    try {
      s.noise.validate();
    } catch (const FieldError& e) {
      c.r.fail(*t->get(e.field()), "field '" + e.field() + "'" + e.detail());
    }
    cell.stations.push_back(s);
  }
  seen.clear();
  for (const toml::table* t : targets) {
    c.only_keys(*t,
                {"id", "kind", "link", "offset_mm", "quat_wxyz", "state", "sigma_mm", "sigma_deg",
                 "std_mm", "std_deg", "identification"},
                "[[target]]");
    Target g;
    g.id = c.r.integer<int>(*t, "id", 0, 0);
    if (!seen.insert(g.id).second)
      c.r.fail(*t, "target " + std::to_string(g.id) + " is given twice");
    const std::string kind = c.r.string(*t, "kind", "point");
    if (kind != "point" && kind != "pose")
      c.r.fail(*t->get("kind"), "field 'kind' = '" + kind + "'; expected point or pose");
    g.kind = kind == "pose" ? TargetKind::Pose : TargetKind::Point;
    const std::string link = c.r.string(*t, "link", "tip");
    if (link != "tip" && link != "base")
      c.r.fail(*t->get("link"), "field 'link' = '" + link + "'; expected tip or base");
    g.link = link == "base" ? TargetLink::Base : TargetLink::Tip;
    g.offset.t = c.vector<3>(*t, "offset_mm", Eigen::Vector3d::Zero());
    if (g.kind == TargetKind::Point && t->get("quat_wxyz"))
      c.r.fail(*t->get("quat_wxyz"), "a point target has no orientation (quat_wxyz)");
    g.offset.R = c.rotation(*t);
    g.state = c.state(*t);
    g.sigma_mm = c.r.number(*t, "sigma_mm", 0);
    g.sigma_deg = c.r.number(*t, "sigma_deg", 0);
    g.outcome = c.outcome(*t, g.std_mm, g.std_deg);
    cell.targets.push_back(g);
  }
  return cell;
}

SensorCell load_sensor_cell(const std::string& path) {
  return parse_sensor_cell(read_file(path), path);
}

std::string format_sensor_cell(const SensorCell& cell, const std::string& header) {
  std::ostringstream s;
  std::istringstream lines(header);
  for (std::string l; std::getline(lines, l);) s << "# " << l << "\n";
  const auto common = [&](BlockState state, double sm, double sd, BlockOutcome outcome,
                          const Eigen::Vector3d& std_mm, const Eigen::Vector3d& std_deg,
                          bool rotation) {
    s << "state = \"" << block_state_name(state) << "\"\n";
    if (state == BlockState::Prior)
      s << "sigma_mm = " << exact_number(sm) << "\nsigma_deg = " << exact_number(sd) << "\n";
    if (outcome != BlockOutcome::Given) {
      s << "identification = \"" << outcome_name(outcome) << "\"\n";
      if (outcome == BlockOutcome::Identified) {
        s << "std_mm = " << array(std_mm) << "\n";
        if (rotation) s << "std_deg = " << array(std_deg) << "\n";
      }
    }
  };
  if (cell.gravity_in_sensor) {
    s << "gravity_frame = \"sensor\"\ngravity = " << array(*cell.gravity_in_sensor) << "\n";
    if (cell.gravity_station >= 0) s << "gravity_station = " << cell.gravity_station << "\n";
  }
  for (const SensorStation& st : cell.stations) {
    s << (cell.stations.size() > 1 ? "\n[[sensor]]\n" : "\n[sensor]\n");
    s << "station = " << st.station << "\n";
    s << "xyz_mm = " << array(st.base_from_sensor.t) << "\n";
    s << "quat_wxyz = " << array(quaternion_from_rotation(st.base_from_sensor.R)) << "\n";
    if (st.noise.any())
      s << "noise_along_mm = " << exact_number(st.noise.along_mm)
        << "\nnoise_along_mm_per_m = " << exact_number(st.noise.along_mm_per_m)
        << "\nnoise_across_mm_per_m = " << exact_number(st.noise.across_mm_per_m) << "\n";
    common(st.state, st.sigma_mm, st.sigma_deg, st.outcome, st.std_mm, st.std_deg, true);
  }
  for (const Target& t : cell.targets) {
    s << "\n[[target]]\nid = " << t.id << "\nkind = \"" << target_kind_name(t.kind)
      << "\"\nlink = \"" << (t.link == TargetLink::Base ? "base" : "tip") << "\"\n";
    s << "offset_mm = " << array(t.offset.t) << "\n";
    if (t.kind == TargetKind::Pose)
      s << "quat_wxyz = " << array(quaternion_from_rotation(t.offset.R)) << "\n";
    common(t.state, t.sigma_mm, t.sigma_deg, t.outcome, t.std_mm, t.std_deg,
           t.kind == TargetKind::Pose);
  }
  return s.str();
}

}  // namespace alcal
