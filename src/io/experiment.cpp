#include "alcal/io/experiment.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <tuple>
#include <type_traits>
#include <variant>

#include "alcal/calib/preset.hpp"
#include "alcal/core/atomic_file.hpp"
#include "alcal/core/error.hpp"
#include "alcal/io/exact_number.hpp"
#include "alcal/io/measurement_csv.hpp"
#include "alcal/select/method_registry.hpp"
#include "alcal/select/selector.hpp"
#include "toml_document.hpp"

namespace alcal {

namespace {

int method_rank(const std::string& m) {
  static const char* order[] = {"random", "gsx", "igs", "mcd", "maxdet", "bait"};
  for (int i = 0; i < 6; ++i)
    if (m == order[i]) return i;
  return 6;
}

}  // namespace

namespace {

// The base settings: every row of the settings table with a grid key the file gives.
void read_base_settings(const toml::table& root, const TomlReader& r, ExperimentGrid& g) {
  for (const SettingRow& row : settings_table()) {
    const toml::node* n = *row.key ? root.get(row.key) : nullptr;
    if (!n) continue;
    g.key_lines[row.key] = int(n->source().begin.line);
    const std::string field = std::string("field '") + row.key + "'";
    std::visit(
        [&](const auto& a) {
          using T = std::decay_t<decltype(a.get(g.base))>;
          T v{};
          if constexpr (std::is_same_v<T, bool>) {
            if (!n->is_boolean()) r.fail(*n, field + " must be true or false");
            v = n->value<bool>().value();
          } else if constexpr (std::is_same_v<T, std::string>) {
            v = r.string(root, row.key, "");
          } else if constexpr (std::is_same_v<T, double>) {
            v = r.number(root, row.key, 0);
            if (row.grid.kind == SettingCheck::Kind::Positive && !(v > 0))
              r.fail(*n, field + " must be > 0");
          } else if constexpr (std::is_same_v<T, std::vector<long>>) {
            const toml::array* arr = n->as_array();
            if (!arr || arr->empty() || !arr->is_homogeneous(toml::node_type::integer))
              r.fail(*n, field + " must be a non-empty array of integers");
            for (const auto& e : *arr) v.push_back(long(e.value<std::int64_t>().value()));
          } else {
            const bool bounded = row.grid.kind == SettingCheck::Kind::AtLeast;
            v = r.integer<T>(root, row.key, T{},
                             bounded ? T(row.grid.lo) : std::numeric_limits<T>::lowest());
          }
          try {
            a.set(g.base, v);
          } catch (const ConfigError& e) {
            r.fail(*n, field + ": " + e.what());
          }
        },
        row.access);
  }
}

}  // namespace

namespace {

// A path a grid file gives, relative to the grid file's folder `dir` (empty stays empty).
std::string grid_relative(const std::filesystem::path& dir, const std::string& v) {
  return v.empty() || std::filesystem::path(v).is_absolute() ? v : (dir / v).string();
}

// The [[replay]] tables: each a log with its robot and cell; names unique among the
// scenarios' and replays' (they prefix the cells' ids).
void read_replays(const toml::table& root, const TomlReader& r, const std::filesystem::path& dir,
                  ExperimentGrid& g) {
  const toml::node* n = root.get("replay");
  if (!n) return;
  const toml::array* a = n->as_array();
  if (!a || a->empty()) r.fail(*n, "field 'replay' must be [[replay]] tables");
  auto path = [&](const std::string& v) { return grid_relative(dir, v); };
  std::set<std::string> names;
  for (const auto& s : g.scenarios) names.insert(std::filesystem::path(s).stem().string());
  static const std::set<std::string> keys = {"name",        "measurements",  "robot",
                                             "base_link",   "tip_link",      "cell",
                                             "length_unit", "test_fraction", "reject_sigma"};
  for (std::size_t i = 0; i < a->size(); ++i) {
    const std::string what = "replay " + std::to_string(i);
    const toml::table* t = (*a)[i].as_table();
    if (!t) r.fail((*a)[i], what + ": must be a table");
    for (auto&& [k, v] : *t)
      if (!keys.count(std::string(k.str())))
        r.fail(v, what + ": unknown field '" + std::string(k.str()) + "'");
    ExperimentGrid::Replay p;
    p.measurements = path(r.string(*t, "measurements", ""));
    if (p.measurements.empty()) r.fail(*t, what + ": needs 'measurements' (the log's path)");
    p.name = r.string(*t, "name", std::filesystem::path(p.measurements).stem().string());
    if (p.name.empty() || p.name.find_first_of("/\\ ,") != std::string::npos)
      r.fail(*t, what + ": name '" + p.name + "' must be non-empty, without '/', ',' or spaces");
    if (!names.insert(p.name).second)
      r.fail(*t, what + ": name '" + p.name +
                     "' is another scenario's or replay's (it prefixes the cells' ids)");
    p.robot = path(r.string(*t, "robot", ""));
    p.base_link = r.string(*t, "base_link", "");
    p.tip_link = r.string(*t, "tip_link", "");
    p.cell = path(r.string(*t, "cell", ""));
    p.length_unit = r.string(*t, "length_unit", p.length_unit);
    try {
      length_unit_scale(p.length_unit);
    } catch (const ConfigError& e) {
      r.fail(*t->get("length_unit"), what + ": field 'length_unit': " + e.what());
    }
    p.test_fraction = r.number(*t, "test_fraction", p.test_fraction);
    if (!(p.test_fraction > 0 && p.test_fraction < 1))
      r.fail(*t->get("test_fraction"), what + ": field 'test_fraction' must be in (0, 1)");
    p.reject_sigma = r.number(*t, "reject_sigma", p.reject_sigma);
    if (p.reject_sigma < 0 || (p.reject_sigma > 0 && p.reject_sigma < 1))
      r.fail(*t->get("reject_sigma"), what + ": field 'reject_sigma' must be 0 or >= 1");
    g.replays.push_back(p);
  }
}

}  // namespace

ConfigError grid_setting_error(const ExperimentGrid& g, const ConfigError& e) {
  const auto* fe = dynamic_cast<const FieldError*>(&e);
  const SettingRow* row = fe ? setting_by_field(fe->field()) : nullptr;
  if (!row || !*row->key || !g.key_lines.count(row->key))
    return ConfigError(g.source + ": " + e.what());
  return ConfigError(g.source + ":" + std::to_string(g.key_lines.at(row->key)) + ": field '" +
                     row->key + "'" + fe->detail());
}

ExperimentGrid parse_grid(const std::string& text, const std::string& source) {
  const toml::table root = parse_toml(text, source);
  const TomlReader r{source};
  // The axes and the robots; every other key is a row of the settings table.
  static const std::set<std::string> grid_keys = {
      "name",  "methods",    "modes",     "pools",       "batch",
      "robot", "true_robot", "scenarios", "model_kinds", "replay"};
  for (auto&& [k, v] : root)
    if (!grid_keys.count(std::string(k.str())) && !setting_by_key(std::string(k.str())))
      r.fail(v, "unknown field '" + std::string(k.str()) + "'");
  ExperimentGrid g;
  g.source = source;
  g.name = r.string(root, "name", g.name);
  read_base_settings(root, r, g);
  // Each axis's names, as the engine's enums: name -> value, or the file's line and why.
  auto names_of = [&](const char* key, auto from_string) {
    std::vector<decltype(from_string(std::string()))> out;
    for (const auto& name : r.strings(root, key)) try {
        out.push_back(from_string(name));
      } catch (const ConfigError& e) {
        r.fail(*root.get(key), std::string("field '") + key + "': " + e.what());
      }
    return out;
  };
  g.methods = names_of("methods", method_from_string);
  g.modes = names_of("modes", selection_mode_from_string);
  const bool pool_mode =
      std::find(g.modes.begin(), g.modes.end(), SelectionMode::Pool) != g.modes.end();
  if (const toml::node* n = root.get("pools")) {
    const toml::array* a = n->as_array();
    if (!a || a->empty()) r.fail(*n, "field 'pools' must be a non-empty array of integers");
    for (const auto& e : *a) {
      if (!e.is_integer() || e.value<std::int64_t>().value() < 1)
        r.fail(*n, "field 'pools': every pool size must be an integer >= 1");
      g.pools.push_back(long(e.value<std::int64_t>().value()));
    }
  } else if (pool_mode && !(root.get("replay") && !root.get("scenarios"))) {
    // (a replay's pool is its log's configurations outside the test set)
    throw ConfigError(source + ": missing field 'pools' (needed by mode 'pool')");
  }
  const toml::node* bn = root.get("batch");
  const toml::array* batches = bn ? bn->as_array() : nullptr;
  // The schedule of every cell with every pool, checked by the library as the cells will be;
  // its error names the key or [[batch]] table that gave the schedule.
  auto check_schedule = [&](const toml::node& at, const std::string& what,
                            const ScheduleSettings& schedule) {
    try {
      validate(schedule);
      for (long p : g.pools)
        if (pool_mode) validate_fits_pool(schedule, p);
    } catch (const FieldError& e) {
      r.fail(at, what + e.detail());
    }
  };
  const ScheduleSettings& base_schedule = g.base.config.schedule;
  if (const toml::node* n = root.get("pose_counts")) {
    if (bn) r.fail(*n, "field 'pose_counts' replaces the [[batch]] tables: give one or the other");
    check_schedule(*n, "field 'pose_counts'", base_schedule);
    g.batches.push_back({0, int(base_schedule.pose_counts.size())});
  } else if (!batches || batches->empty()) {
    throw ConfigError(source + ": no [[batch]] tables (each with size and iterations)");
  }
  for (std::size_t i = 0; batches && i < batches->size(); ++i) {
    const toml::table* t = (*batches)[i].as_table();
    if (!t) r.fail((*batches)[i], "batch " + std::to_string(i) + ": must be a table");
    for (auto&& [k, v] : *t)
      if (k.str() != "size" && k.str() != "iterations")
        r.fail(v, "batch " + std::to_string(i) + ": unknown field '" + std::string(k.str()) + "'");
    if (!t->get("size") || !t->get("iterations"))
      r.fail(*t, "batch " + std::to_string(i) + ": needs 'size' and 'iterations'");
    ExperimentGrid::Batch b{r.integer<long>(*t, "size", 0, 1),
                            r.integer<int>(*t, "iterations", 0, 1)};
    ScheduleSettings schedule = base_schedule;
    schedule.batch = b.size;
    schedule.iterations = b.iterations;
    check_schedule(*t, "batch " + std::to_string(i) + ": size", schedule);
    g.batches.push_back(b);
  }
  try {
    validate_member("stopping", [&] { validate(g.base.config.stopping); });
  } catch (const ConfigError& e) {
    throw grid_setting_error(g, e);
  }
  // Robot paths are relative to the grid file.
  const auto dir = std::filesystem::path(source).parent_path();
  auto path_field = [&](const char* key) { return grid_relative(dir, r.string(root, key, "")); };
  g.robot = path_field("robot");
  g.true_robot = path_field("true_robot");
  if (const toml::node* n = root.get("scenarios")) {
    for (const char* other : {"robot", "true_robot", "noise_pos", "noise_rot"})
      if (root.get(other))
        r.fail(*n, std::string("field 'scenarios' names the robots and the noise: remove '") +
                       other + "'");
    for (const auto& s : r.strings(root, "scenarios")) {
      // Loaded by the runner, not here: merge parses the grid's copy, away from the files.
      g.scenarios.push_back(grid_relative(dir, s));
    }
  }
  if (root.get("model_kinds")) g.model_kinds = names_of("model_kinds", model_kind_from_string);
  read_replays(root, r, dir, g);
  return g;
}

ExperimentGrid load_grid(const std::string& path) { return parse_grid(read_file(path), path); }

std::string Cell::id() const {
  return (scenario_name.empty() ? "" : scenario_name + "_") +
         (model == ModelKind::Mlp ? "" : to_string(model) + "_") + to_string(method) + "_" +
         to_string(mode) + "_b" + std::to_string(batch) + "_p" + std::to_string(pool) + "_r" +
         std::to_string(rep);
}

namespace {

// Why `method` does not run with `model` under the grid's feature map (empty: it runs).
std::string skip_reason(Method method, ModelKind model, FeatureMap f) {
  const MethodInfo& m = method_info(method);
  const bool dh_features = f == FeatureMap::Jacobian || f == FeatureMap::Combined;
  const bool net_features =
      f == FeatureMap::Grad || f == FeatureMap::Last || f == FeatureMap::Combined;
  if (model == ModelKind::Dh && m.needs_network)
    return "model kind dh has no network to predict with or drop out of";
  if (!m.design || m.own_features) return "";  // auto runs with every model kind
  // With auto features maxdet and bait linearize a DH model, which the plain MLP lacks;
  // lcmd works without one.
  if (model == ModelKind::Mlp && (dh_features || (f == FeatureMap::Auto && method != Method::Lcmd)))
    return "model kind mlp has no DH model for " + to_string(f) + " features";
  if (model == ModelKind::Dh && net_features)
    return "model kind dh has no network for " + to_string(f) + " features";
  return "";
}

}  // namespace

std::vector<Cell> grid_cells(const ExperimentGrid& g) {
  std::vector<Cell> cells;
  // What the cells measure: the scenarios, then the replays (or the grid's robots).
  struct Source {
    std::string scenario, name;
    int replay = -1;
  };
  std::vector<Source> sources;
  for (const auto& s : g.scenarios)
    sources.push_back({s, std::filesystem::path(s).stem().string()});
  for (std::size_t i = 0; i < g.replays.size(); ++i)
    sources.push_back({"", g.replays[i].name, int(i)});
  if (sources.empty()) sources.push_back({});
  const FeatureMap f = g.base.config.selection.design.features;
  for (const auto& [scenario, name, replay] : sources) {
    for (const ModelKind model : g.model_kinds)
      for (const SelectionMode mode : g.modes)
        for (const auto& b : g.batches) {
          // A replay's pool is its log's: pool 0 in its cells' ids.
          const std::vector<long> pools =
              mode == SelectionMode::Pool && replay < 0 ? g.pools : std::vector<long>{0};
          for (long pool : pools)
            for (const Method method : g.methods) {
              if (!skip_reason(method, model, f).empty()) continue;
              for (int rep = 0; rep < g.base.config.schedule.repetitions; ++rep)
                cells.push_back(
                    {method, mode, b.size, pool, b.iterations, rep, scenario, name, model, replay});
            }
        }
  }
  return cells;
}

std::vector<std::string> grid_skips(const ExperimentGrid& g) {
  std::vector<std::string> out;
  const FeatureMap f = g.base.config.selection.design.features;
  for (const ModelKind model : g.model_kinds)
    for (const Method method : g.methods) {
      const std::string why = skip_reason(method, model, f);
      if (!why.empty())
        out.push_back(to_string(method) + " with model kind " + to_string(model) + ": " + why);
    }
  return out;
}

std::vector<ResultRow> parse_results(const std::string& text, const std::string& source) {
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  std::vector<ResultRow> rows;
  const std::string header = results_header();
  while (std::getline(in, line)) {
    ++line_no;
    if (line_no == 1) {
      if (line + "\n" != header)
        throw FileError(source + ":1: not a results table (expected the header " +
                        header.substr(0, header.size() - 1) + ")");
      continue;
    }
    if (line.empty()) continue;
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) f.push_back(cell);
    if (!line.empty() && line.back() == ',') f.push_back("");  // an empty last field
    if (f.size() != 16)
      throw FileError(source + ":" + std::to_string(line_no) + ": expected 16 columns, found " +
                      std::to_string(f.size()));
    try {
      ResultRow r;
      r.key = {f[0], f[1], std::stol(f[2]), std::stol(f[3]), f[14], f[15]};
      r.record.repetition = std::stoi(f[4]);
      r.record.iteration = std::stoi(f[5]);
      r.record.n_train = std::stol(f[6]);
      r.record.errors = {std::stod(f[7]), std::stod(f[8]), std::stod(f[9])};
      r.record.travel_deg = std::stod(f[10]);
      r.record.validation_mm = std::stod(f[11]);
      r.record.uncertainty = std::stod(f[12]);
      r.record.stopped_by = f[13];
      rows.push_back(r);
    } catch (const std::exception&) {
      throw FileError(source + ":" + std::to_string(line_no) + ": malformed number");
    }
  }
  if (line_no == 0) throw FileError(source + ": empty file");
  return rows;
}

namespace {

// scenario, model, mode, batch, pool, rank, method, iteration
using GroupKey =
    std::tuple<std::string, std::string, std::string, long, long, int, std::string, int>;

struct Group {
  CellKey key;
  IterationSummary s;
};

std::vector<Group> groups(const std::vector<ResultRow>& rows) {
  std::map<GroupKey, std::vector<IterationRecord>> by;
  std::map<GroupKey, CellKey> keys;
  for (const auto& r : rows) {
    const GroupKey k{r.key.scenario, r.key.model,       r.key.mode,
                     r.key.batch,    r.key.pool,        method_rank(r.key.method),
                     r.key.method,   r.record.iteration};
    by[k].push_back(r.record);
    keys[k] = r.key;
  }
  std::vector<Group> out;
  for (const auto& [k, recs] : by) out.push_back({keys[k], summarize(recs).front()});
  return out;
}

const Group* random_of(const std::vector<Group>& gs, const Group& g) {
  for (const auto& o : gs)
    if (o.key.method == "random" && o.key.scenario == g.key.scenario &&
        o.key.model == g.key.model && o.key.mode == g.key.mode && o.key.batch == g.key.batch &&
        o.key.pool == g.key.pool && o.s.n_train == g.s.n_train && o.s.iteration == g.s.iteration)
      return &o;
  return nullptr;
}

}  // namespace

std::string summary_csv(const std::vector<ResultRow>& rows) {
  const auto gs = groups(rows);
  std::string s =
      "method,mode,batch,pool,iteration,n_train,reps,position_mm,position_sem,angular_rad,angular_"
      "sem,geodesic_deg,"
      "geodesic_sem,ratio_position,ratio_angular,travel_deg,scenario,model\n";
  for (const auto& g : gs) {
    const Group* r = random_of(gs, g);
    s += g.key.method + "," + g.key.mode + "," + std::to_string(g.key.batch) + "," +
         std::to_string(g.key.pool) + "," + std::to_string(g.s.iteration) + "," +
         std::to_string(g.s.n_train) + "," + std::to_string(g.s.repetitions) + "," +
         exact_number(g.s.mean.position_mm) + "," + exact_number(g.s.sem.position_mm) + "," +
         exact_number(g.s.mean.angular_rad) + "," + exact_number(g.s.sem.angular_rad) + "," +
         exact_number(g.s.mean.geodesic_deg) + "," + exact_number(g.s.sem.geodesic_deg) + "," +
         (r ? exact_number(r->s.mean.position_mm / g.s.mean.position_mm) : "") + "," +
         (r ? exact_number(r->s.mean.angular_rad / g.s.mean.angular_rad) : "") + "," +
         exact_number(g.s.travel_deg) + "," + g.key.scenario + "," + g.key.model + "\n";
  }
  return s;
}

namespace {
std::string skipped_lines(const std::vector<std::string>& skipped) {
  if (skipped.empty()) return "";
  std::string s = "\nNot run (the grid asks for them, the model kind cannot run them):\n";
  for (const auto& line : skipped) s += "- " + line + "\n";
  return s;
}
}  // namespace

std::string summary_markdown(const std::vector<ResultRow>& rows, const std::string& title,
                             std::size_t cells_merged, std::size_t cells_expected,
                             const std::vector<std::string>& skipped) {
  const auto gs = groups(rows);
  std::string s =
      "# " + title + "\n\nCells merged: " + std::to_string(cells_merged) + " of " +
      std::to_string(cells_expected) +
      (cells_merged < cells_expected ? " (a partial study: alcal merge --partial)" : "") + ".\n" +
      skipped_lines(skipped) +
      "\nMean ± standard error over repetitions; ratio = e_R / e_AL (thesis Eq. 5.1, > 1: "
      "better than Random).\n";
  std::string current;
  char buf[512];
  for (const auto& g : gs) {
    const std::string section =
        (g.key.scenario == "none" ? "" : "scenario " + g.key.scenario + ", ") +
        (g.key.model == "mlp" ? "" : "model " + g.key.model + ", ") + g.key.mode + " mode" +
        (g.key.batch ? ", batch " + std::to_string(g.key.batch) : ", pose-count schedule") +
        (g.key.mode == "pool" ? ", pool " + std::to_string(g.key.pool) : "");
    if (section != current) {
      current = section;
      s += "\n## " + section +
           "\n\n| method | iteration | n_train | position [mm] | angular [rad] | geodesic [deg] | "
           "ratio (position) | travel [deg] |\n"
           "|---|---|---|---|---|---|---|---|\n";
    }
    const Group* r = random_of(gs, g);
    std::snprintf(
        buf, sizeof buf,
        "| %s | %d | %ld | %.3f ± %.3f | %.5f ± %.5f | %.3f ± %.3f | %s | %.0f |\n",
        g.key.method.c_str(), g.s.iteration, long(g.s.n_train), g.s.mean.position_mm,
        g.s.sem.position_mm, g.s.mean.angular_rad, g.s.sem.angular_rad, g.s.mean.geodesic_deg,
        g.s.sem.geodesic_deg,
        r ? (std::to_string(r->s.mean.position_mm / g.s.mean.position_mm).substr(0, 5)).c_str()
          : "",
        g.s.travel_deg);
    s += buf;
  }
  return s;
}

}  // namespace alcal
