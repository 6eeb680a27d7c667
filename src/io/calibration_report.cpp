#include "alcal/io/calibration_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "alcal/core/atomic_file.hpp"
#include "alcal/core/error.hpp"
#include "alcal/io/json_value.hpp"
#include "alcal/io/measurement_csv.hpp"
#include "alcal/io/sensor_cell_file.hpp"
#include "alcal/io/svg_plot.hpp"
#include "alcal/measure/cell_identification.hpp"
#include "alcal/model/model.hpp"
#include "alcal/version.hpp"

namespace alcal {

namespace {

constexpr double kDegPerRad = 180 / 3.14159265358979323846;

std::string fmt_num(double v, int digits = 4) {
  if (!std::isfinite(v)) return "nan";
  char b[40];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

// Parameter names whose values are angles (rad in the report file, degrees here).
bool is_angle(const std::string& name) {
  for (const char* s : {".alpha", ".theta", ".rx", ".ry", ".rz"}) {
    const std::string suffix(s);
    if (name.size() >= suffix.size() &&
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0)
      return true;
  }
  return false;
}

struct Curve {
  std::string scenario, model, method, mode;
  std::vector<double> n, pos, pos_sem, geo, geo_sem, reps;
};

std::vector<Curve> curves_of(const std::vector<ResultRow>& rows) {
  std::map<std::vector<std::string>, std::map<double, std::vector<const ResultRow*>>> groups;
  for (const ResultRow& r : rows)
    groups[{r.key.scenario, r.key.model, r.key.method, r.key.mode}][double(r.record.n_train)]
        .push_back(&r);
  std::vector<Curve> out;
  for (const auto& [key, by_n] : groups) {
    Curve c{key[0], key[1], key[2], key[3], {}, {}, {}, {}, {}, {}};
    for (const auto& entry : by_n) {
      const double n = entry.first;
      const std::vector<const ResultRow*>& rs = entry.second;
      const auto stats = [&](auto get, double& mean, double& sem) {
        double s = 0;
        for (const ResultRow* r : rs) s += get(*r);
        mean = s / double(rs.size());
        double v = 0;
        for (const ResultRow* r : rs) v += (get(*r) - mean) * (get(*r) - mean);
        sem = rs.size() > 1 ? std::sqrt(v / double(rs.size() - 1) / double(rs.size())) : 0.0;
      };
      double pm, ps, gm, gs;
      stats([](const ResultRow& r) { return r.record.errors.position_mm; }, pm, ps);
      stats([](const ResultRow& r) { return r.record.errors.geodesic_deg; }, gm, gs);
      c.n.push_back(n);
      c.pos.push_back(pm);
      c.pos_sem.push_back(ps);
      c.geo.push_back(gm);
      c.geo_sem.push_back(gs);
      c.reps.push_back(double(rs.size()));
    }
    out.push_back(c);
  }
  return out;
}

const char* kStyle =
    "body{font-family:sans-serif;max-width:1180px;margin:1.5em auto;padding:0 1em;color:#222}"
    "h1{font-size:1.5em}h2{font-size:1.15em;border-bottom:1px solid #ccc;padding-bottom:.2em;"
    "margin-top:1.6em}table{border-collapse:collapse;font-size:.85em;margin:.5em 0}"
    "td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}th{background:#f3f3f3}"
    "td.l,th.l{text-align:left}.summary{font-size:1.05em;background:#f4f8fb;padding:.6em .8em;"
    "border-left:4px solid #1f77b4}.grid{display:flex;flex-wrap:wrap;gap:8px}"
    ".held{color:#888}.note{color:#555;font-size:.85em}"
    "@media print{.grid{display:block}h2{page-break-after:avoid}}";

std::string error_table(const std::vector<TargetErrorSummary>& before,
                        const std::vector<TargetErrorSummary>& after, bool pose) {
  std::string t =
      "<table><tr><th class=\"l\">target</th><th class=\"l\">model</th><th>n</th>"
      "<th>mean [mm]</th><th>rms [mm]</th><th>p95 [mm]</th><th>max [mm]</th>";
  if (pose) t += "<th>mean [deg]</th><th>p95 [deg]</th><th>max [deg]</th>";
  t += "</tr>";
  const auto rows = [&](const std::vector<TargetErrorSummary>& s, const char* label) {
    for (const auto& r : s) {
      t += "<tr><td class=\"l\">" + (r.target < 0 ? std::string("all") : std::to_string(r.target)) +
           "</td><td class=\"l\">" + label + "</td><td>" + std::to_string(r.n) + "</td><td>" +
           fmt_num(r.mean_mm) + "</td><td>" + fmt_num(r.rms_mm) + "</td><td>" + fmt_num(r.p95_mm) +
           "</td><td>" + fmt_num(r.max_mm) + "</td>";
      if (pose)
        t += "<td>" + fmt_num(r.mean_deg) + "</td><td>" + fmt_num(r.p95_deg) + "</td><td>" +
             fmt_num(r.max_deg) + "</td>";
      t += "</tr>";
    }
  };
  rows(before, "before");
  rows(after, "after");
  return t + "</table>";
}

std::string summary_json(const std::vector<TargetErrorSummary>& s) {
  std::string out = "[";
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto& r = s[i];
    out += (i ? "," : "") + std::string("{\"target\":") + std::to_string(r.target) +
           ",\"n\":" + std::to_string(r.n) + ",\"mean_mm\":" + json_number(r.mean_mm) +
           ",\"rms_mm\":" + json_number(r.rms_mm) + ",\"p95_mm\":" + json_number(r.p95_mm) +
           ",\"max_mm\":" + json_number(r.max_mm) + ",\"mean_deg\":" + json_number(r.mean_deg) +
           ",\"p95_deg\":" + json_number(r.p95_deg) + ",\"max_deg\":" + json_number(r.max_deg) +
           "}";
  }
  return out + "]";
}

std::string vector_json(const Eigen::VectorXd& v) {
  std::string out = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) out += (i ? "," : "") + json_number(v[i]);
  return out + "]";
}

}  // namespace

ReportInputs report_inputs(const RobotSource& nominal, const ReportFiles& f) {
  ReportInputs in;
  in.robot_name = nominal.chain.name();
  in.joint_names = joint_names(nominal);
  in.lower = nominal.chain.lower();
  in.upper = nominal.chain.upper();
  if (!f.measurements.empty()) {
    const MeasurementSet m = read_measurements(f.measurements, {.dof = nominal.chain.dof(),
                                                                .joint_names = in.joint_names,
                                                                .length_scale = f.length_scale})
                                 .set;
    CellIdentificationOptions hold;
    hold.hold_kinematics = true;
    const auto fitted = identify_with_cell(nominal.chain, m, unknown_cell(m), hold);
    in.before = target_errors(nominal.chain.forward_batch(m.Q), m, fitted.cell);
    if (!f.model.empty()) {
      if (f.cell.empty())
        throw ConfigError(
            "a calibrated model with measurements needs its cell (identify's cell file)");
      const SensorCell cell = load_sensor_cell(f.cell);
      const bool model_file =
          f.model.size() > 4 && f.model.compare(f.model.size() - 4, 4, ".alm") == 0;
      const Eigen::MatrixXd tips =
          model_file ? load_model(f.model).predict_poses(m.Q)
                     : load_robot_source(f.model,
                                         {.base_link = nominal.urdf ? nominal.urdf->base_link : "",
                                          .tip_link = nominal.urdf ? nominal.urdf->tip_link : ""})
                           .chain.forward_batch(m.Q);
      in.after = target_errors(tips, m, cell);
    }
    in.measurements = m;
  }
  if (!f.observability.empty())
    in.observability = parse_json(read_file(f.observability), f.observability);
  for (const std::string& r : f.results) {
    const auto rows = parse_results(read_file(r), r);
    in.results.insert(in.results.end(), rows.begin(), rows.end());
  }
  return in;
}

std::string machine_description() {
  std::string cpu = "unknown CPU";
  std::ifstream info("/proc/cpuinfo");
  for (std::string l; std::getline(info, l);)
    if (l.rfind("model name", 0) == 0) {
      cpu = l.substr(l.find(':') + 2);
      break;
    }
  return cpu + ", " + std::to_string(std::thread::hardware_concurrency()) + " cores";
}

std::string report_date() {
  std::time_t t = std::time(nullptr);
  if (const char* e = std::getenv("SOURCE_DATE_EPOCH"))
    t = std::time_t(std::strtoll(e, nullptr, 10));
  std::tm tm{};
  gmtime_r(&t, &tm);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%d %H:%M UTC", &tm);
  return b;
}

Report make_report(const ReportInputs& in) {
  const bool have_errors = in.measurements && (in.before || in.after);
  if (!have_errors && !in.observability && in.results.empty())
    throw ConfigError(
        "nothing to report: give measurements with a robot or model, an observability report, or "
        "results");
  std::string body, json = "{\n";
  const bool pose = in.measurements && in.measurements->kind == TargetKind::Pose;
  std::vector<TargetErrorSummary> before, after;
  if (have_errors) {
    if (in.before) before = summarize_target_errors(*in.before, *in.measurements);
    if (in.after) after = summarize_target_errors(*in.after, *in.measurements);
  }
  // The summary line.
  std::string summary;
  if (!after.empty()) {
    const auto& a = after.back();
    summary = "After calibration the " + std::to_string(a.n) + " measured targets are " +
              fmt_num(a.mean_mm) + " mm (mean; p95 " + fmt_num(a.p95_mm) + ", max " +
              fmt_num(a.max_mm) + " mm) from where the model puts them";
    if (!before.empty())
      summary += "; the nominal arm with its cell fitted: " + fmt_num(before.back().mean_mm) +
                 " mm, " + fmt_num(before.back().mean_mm / a.mean_mm, 3) + " times farther";
    summary += ".";
    if (a.max_mm < 1e-6)
      summary +=
          " Every error after calibration is below 1e-6 mm: the model reproduces the "
          "measurements exactly (a noise-free recovery).";
  } else if (!before.empty()) {
    summary = "The nominal arm with its cell fitted is " + fmt_num(before.back().mean_mm) +
              " mm (mean) from the measured targets.";
  }
  const std::vector<Curve> curves = curves_of(in.results);
  // The best method at each pose count, per scenario and model.
  std::map<std::pair<std::string, std::string>, std::map<double, std::pair<std::string, double>>>
      winners;
  for (const Curve& c : curves)
    for (std::size_t i = 0; i < c.n.size(); ++i) {
      if (c.n[i] <= 0) continue;  // the nominal model, before any measured pose
      auto& w = winners[{c.scenario, c.model}][c.n[i]];
      if (w.first.empty() || c.pos[i] < w.second) w = {c.method, c.pos[i]};
    }
  if (summary.empty() && !winners.empty()) {
    summary = "Best selector at the most measured poses:";
    for (const auto& [key, by_n] : winners) {
      if (by_n.empty()) continue;
      const auto& [n, best] = *by_n.rbegin();
      const std::string group =
          key.first + (key.first.empty() || key.second.empty() ? "" : ", ") + key.second;
      summary += (summary.back() == ':' ? " " : "; ") + (group.empty() ? "" : group + ": ") +
                 best.first + " at " + fmt_num(n) + " poses (" + fmt_num(best.second) + " mm)";
    }
    summary += ".";
  }
  if (summary.empty() && in.observability) {
    const JsonValue* rank = in.observability->find("rank");
    const JsonValue* params = in.observability->find("parameters");
    summary = "Identification: rank " + fmt_num(rank ? rank->number : 0) + " of " +
              fmt_num(params ? params->number : 0) + " estimated parameters.";
  }
  body += "<p class=\"summary\">" + xml_escape(summary) + "</p>";
  json += "\"summary\": " + json_quoted(summary) + ",\n";

  if (have_errors) {
    const MeasurementSet& m = *in.measurements;
    body += "<h2>Errors before and after</h2>";
    body +=
        "<p class=\"note\">The distance between each measured target (mapped into the base "
        "frame by its cell) and where the model puts it, on " +
        xml_escape(in.error_rows.empty() ? "the measurements given" : in.error_rows) + "." +
        std::string(in.before ? " Before: the nominal arm with only its cell fitted to them."
                              : "") +
        (in.after ? " After: the calibrated model." : "") + "</p>";
    body += error_table(before, after, pose);
    std::vector<double> b_mm, a_mm;
    if (in.before)
      b_mm.assign(in.before->position_mm.data(),
                  in.before->position_mm.data() + in.before->position_mm.size());
    if (in.after)
      a_mm.assign(in.after->position_mm.data(),
                  in.after->position_mm.data() + in.after->position_mm.size());
    body += "<div class=\"grid\">";
    const auto hist = [&](const std::vector<double>& v, const char* title, int color) {
      if (v.empty()) return;
      const double hi = std::max(*std::max_element(v.begin(), v.end()), 1e-12);
      SvgChart c;
      c.title = title;
      c.x_label = "error [mm]";
      c.y_label = "measurements";
      c.width = 420;
      c.height = 260;
      c.series.push_back(histogram("", v, 0, hi, 30, color));
      c.fixed_x = true;
      c.x_min = 0;
      c.x_max = hi;
      body += svg_chart(c);
    };
    hist(b_mm, "before: nominal arm, cell fitted", 1);
    hist(a_mm, "after: calibrated", 0);
    body += "</div>";
    // The error over the workspace.
    body += std::string("<h2>Error over the workspace</h2><p class=\"note\">The ") +
            (a_mm.empty() ? "nominal arm's" : "calibrated model's") +
            " error against each joint's angle.</p><div class=\"grid\">";
    for (int j = 0; j < m.dof(); ++j) {
      SvgChart c;
      const std::string name = std::size_t(j) < in.joint_names.size()
                                   ? in.joint_names[std::size_t(j)]
                                   : "q" + std::to_string(j);
      c.title = name;
      c.x_label = name + " [deg]";
      c.y_label = "error [mm]";
      c.width = 280;
      c.height = 190;
      std::vector<double> q(std::size_t(m.size()));
      for (Eigen::Index r = 0; r < m.size(); ++r) q[std::size_t(r)] = m.Q(j, r) * kDegPerRad;
      // After calibration where there is one (the error that is left), else before.
      if (!a_mm.empty())
        c.series.push_back({"", q, a_mm, {}, SvgSeries::Points, 0});
      else
        c.series.push_back({"", q, b_mm, {}, SvgSeries::Points, 1});
      body += svg_chart(c);
    }
    body += "</div>";
    // Coverage of each joint's range: the measured values as ticks on the range.
    body += "<h2>Coverage of the joint ranges</h2>";
    std::string svg;
    const int row_h = 22, w = 760;
    svg += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + std::to_string(w) +
           "\" height=\"" + std::to_string(row_h * m.dof() + 10) +
           "\" font-family=\"sans-serif\" font-size=\"11\">";
    json += "\"coverage\": [";
    for (int j = 0; j < m.dof(); ++j) {
      const double lo = j < in.lower.size() ? in.lower[j] : m.Q.row(j).minCoeff();
      const double hi = j < in.upper.size() ? in.upper[j] : m.Q.row(j).maxCoeff();
      const double span = std::max(hi - lo, 1e-12);
      std::vector<char> bins(36, 0);
      const double y = 6 + row_h * j;
      const std::string name = std::size_t(j) < in.joint_names.size()
                                   ? in.joint_names[std::size_t(j)]
                                   : "q" + std::to_string(j);
      svg += "<text x=\"4\" y=\"" + fmt_num(y + 11) + "\">" + xml_escape(name) + "</text>";
      svg += "<rect x=\"90\" y=\"" + fmt_num(y + 2) +
             "\" width=\"560\" height=\"12\" fill=\"#eee\" stroke=\"#999\"/>";
      for (Eigen::Index r = 0; r < m.size(); ++r) {
        const double f = std::clamp((m.Q(j, r) - lo) / span, 0.0, 1.0);
        bins[std::min<std::size_t>(35, std::size_t(f * 36))] = 1;
        svg += "<line x1=\"" + fmt_num(90 + 560 * f) + "\" y1=\"" + fmt_num(y + 2) + "\" x2=\"" +
               fmt_num(90 + 560 * f) + "\" y2=\"" + fmt_num(y + 14) +
               "\" stroke=\"#1f77b4\" stroke-opacity=\"0.5\"/>";
      }
      const double covered = double(std::count(bins.begin(), bins.end(), 1)) / 36;
      svg += "<text x=\"660\" y=\"" + fmt_num(y + 11) + "\">" + fmt_num(100 * covered, 3) +
             " % covered</text>";
      json += (j ? "," : "") + std::string("{\"joint\":") + json_quoted(name) +
              ",\"lower_deg\":" + json_number(lo * kDegPerRad) +
              ",\"upper_deg\":" + json_number(hi * kDegPerRad) +
              ",\"min_deg\":" + json_number(m.Q.row(j).minCoeff() * kDegPerRad) +
              ",\"max_deg\":" + json_number(m.Q.row(j).maxCoeff() * kDegPerRad) +
              ",\"covered_fraction\":" + json_number(covered) + "}";
    }
    svg += "</svg>";
    json += "],\n";
    body +=
        "<p class=\"note\">Each tick is a measured configuration; the share of 36 equal "
        "parts of the range that hold one is the coverage.</p>" +
        svg;
    json += "\"errors\": {\"before\": " + summary_json(before) +
            ", \"after\": " + summary_json(after) + "},\n\"row_errors_mm\": {\"before\": " +
            (in.before ? vector_json(in.before->position_mm) : std::string("[]")) +
            ", \"after\": " + (in.after ? vector_json(in.after->position_mm) : std::string("[]")) +
            "},\n";
  }

  if (in.observability) {
    const JsonValue& o = *in.observability;
    const auto n = [&](const char* k) {
      const JsonValue* v = o.find(k);
      return v ? v->number_or(std::nan("")) : std::nan("");
    };
    body += "<h2>Identified parameters</h2>";
    body += "<p>Rank " + fmt_num(n("rank")) + " of " + fmt_num(n("parameters")) +
            " estimated parameters; scaled condition number " + fmt_num(n("condition_number")) +
            "; O1 " + fmt_num(n("o1")) + "; from " + fmt_num(n("measurements")) +
            " measurements.</p>";
    if (const JsonValue* sv = o.find("singular_values"); sv && !sv->items.empty()) {
      SvgChart c;
      c.title = "singular values of the scaled identification Jacobian";
      c.x_label = "index";
      c.y_label = "singular value";
      c.log_y = true;
      c.width = 560;
      c.height = 240;
      SvgSeries s{"", {}, {}, {}, SvgSeries::Line, 0};
      for (std::size_t i = 0; i < sv->items.size(); ++i) {
        s.x.push_back(double(i + 1));
        s.y.push_back(sv->items[i].number_or(std::nan("")));
      }
      c.series.push_back(s);
      body += svg_chart(c);
    }
    if (const JsonValue* dirs = o.find("unidentifiable_directions"); dirs && !dirs->items.empty()) {
      body +=
          "<p>Directions the measurements cannot separate (only the combination is seen):</p><ul>";
      for (const JsonValue& d : dirs->items) {
        std::string t;
        for (std::size_t k = 0; k < d.keys.size(); ++k)
          t += (t.empty() ? "" : " ") + fmt_num(d.items[k].number, 2) + "·" + d.keys[k];
        body += "<li>" + xml_escape(t) + "</li>";
      }
      body += "</ul>";
    }
    if (const JsonValue* ps = o.find("parameters_detail")) {
      body +=
          "<table><tr><th class=\"l\">block</th><th class=\"l\">parameter</th><th "
          "class=\"l\">role</th>"
          "<th>change from nominal</th><th>σ</th><th class=\"l\">unit</th></tr>";
      for (const char* block : {"kinematic", "sensor", "target"})
        for (const JsonValue& p : ps->items) {
          const JsonValue* b = p.find("block");
          if (!b || b->text != block) continue;
          const std::string name = p.find("name") ? p.find("name")->text : "";
          const std::string role = p.find("role") ? p.find("role")->text : "";
          const bool angle = is_angle(name);
          const double scale = angle ? kDegPerRad : 1;
          const JsonValue* ch = p.find("change");
          const JsonValue* sd = p.find("std");
          const JsonValue* id = p.find("identifiable");
          const bool held = role != "estimated";
          std::string sigma = held                   ? "held"
                              : (id && !id->boolean) ? "not alone"
                              : sd                   ? fmt_num(sd->number * scale)
                                                     : "";
          body += std::string("<tr") + (held ? " class=\"held\"" : "") + "><td class=\"l\">" +
                  block + "</td><td class=\"l\">" + xml_escape(name) + "</td><td class=\"l\">" +
                  xml_escape(role) + "</td><td>" +
                  (ch ? fmt_num(ch->number * scale) : std::string("")) + "</td><td>" + sigma +
                  "</td><td class=\"l\">" + (angle ? "deg" : "mm") + "</td></tr>";
        }
      body += "</table>";
    }
    if (const JsonValue* rej = o.find("rejected_rows"); rej && !rej->items.empty()) {
      body += "<p>" + std::to_string(rej->items.size()) + " rows rejected as outliers:</p><ul>";
      for (const JsonValue& r : rej->items)
        body += "<li>" + xml_escape(r.find("where") ? r.find("where")->text : "") + ": " +
                fmt_num(r.find("residual_mm") ? r.find("residual_mm")->number : 0) + " mm</li>";
      body += "</ul>";
    }
    json += "\"identification\": {\"rank\": " + json_number(n("rank")) +
            ", \"parameters\": " + json_number(n("parameters")) +
            ", \"condition_number\": " + json_number(n("condition_number")) +
            ", \"o1\": " + json_number(n("o1")) + "},\n";
  }

  if (!curves.empty()) {
    body += "<h2>Error against measured poses</h2><div class=\"grid\">";
    std::set<std::pair<std::string, std::string>> groups;
    for (const Curve& c : curves) groups.insert({c.scenario, c.model});
    for (const auto& [scenario, model] : groups)
      for (int which = 0; which < 2; ++which) {
        SvgChart chart;
        chart.title =
            (scenario.empty() ? std::string() : scenario + ", ") + (model.empty() ? "" : model);
        chart.x_label = "measured poses";
        chart.y_label = which == 0 ? "position error [mm]" : "orientation error [deg]";
        chart.log_x = chart.log_y = true;
        chart.width = 520;
        int color = 0;
        for (const Curve& c : curves) {
          if (c.scenario != scenario || c.model != model) continue;
          chart.series.push_back(
              {c.method + (c.mode == "pool" || c.mode.empty() ? "" : " (" + c.mode + ")"), c.n,
               which == 0 ? c.pos : c.geo, which == 0 ? c.pos_sem : c.geo_sem, SvgSeries::Line,
               color++});
        }
        body += svg_chart(chart);
      }
    body += "</div><p class=\"note\">Means over the repetitions with ±1 standard error bands.</p>";
    body +=
        "<table><tr><th class=\"l\">scenario</th><th class=\"l\">model</th><th>measured poses</th>"
        "<th class=\"l\">best selector</th><th>position [mm]</th></tr>";
    json += "\"results\": [";
    bool first = true;
    for (const Curve& c : curves)
      for (std::size_t i = 0; i < c.n.size(); ++i) {
        json += (first ? "" : ",") + std::string("{\"scenario\":") + json_quoted(c.scenario) +
                ",\"model\":" + json_quoted(c.model) + ",\"method\":" + json_quoted(c.method) +
                ",\"mode\":" + json_quoted(c.mode) + ",\"n_train\":" + json_number(c.n[i]) +
                ",\"reps\":" + json_number(c.reps[i]) +
                ",\"position_mm\":" + json_number(c.pos[i]) +
                ",\"position_sem\":" + json_number(c.pos_sem[i]) +
                ",\"geodesic_deg\":" + json_number(c.geo[i]) +
                ",\"geodesic_sem\":" + json_number(c.geo_sem[i]) + "}";
        first = false;
      }
    json += "],\n\"winners\": [";
    first = true;
    for (const auto& [key, by_n] : winners)
      for (const auto& [n, best] : by_n) {
        body += "<tr><td class=\"l\">" + xml_escape(key.first) + "</td><td class=\"l\">" +
                xml_escape(key.second) + "</td><td>" + fmt_num(n) + "</td><td class=\"l\">" +
                xml_escape(best.first) + "</td><td>" + fmt_num(best.second) + "</td></tr>";
        json += (first ? "" : ",") + std::string("{\"scenario\":") + json_quoted(key.first) +
                ",\"model\":" + json_quoted(key.second) + ",\"n_train\":" + json_number(n) +
                ",\"method\":" + json_quoted(best.first) +
                ",\"position_mm\":" + json_number(best.second) + "}";
        first = false;
      }
    body += "</table>";
    json += "],\n";
  }

  body += "<h2>What was run</h2><table>";
  const std::pair<const char*, std::string> prov[] = {
      {"command", in.command},
      {"alcal", std::string(ALCAL_VERSION) + " (commit " + ALCAL_GIT_COMMIT + ")"},
      {"date", in.date},
      {"machine", in.machine},
      {"seed", in.seed},
      {"robot", in.robot_name}};
  json += "\"provenance\": {";
  bool first = true;
  for (const auto& [k, v] : prov) {
    if (v.empty()) continue;
    body += "<tr><th class=\"l\">" + std::string(k) + "</th><td class=\"l\">" + xml_escape(v) +
            "</td></tr>";
    json += (first ? "" : ", ") + json_quoted(k) + ": " + json_quoted(v);
    first = false;
  }
  json += "}\n}\n";
  body += "</table>";
  Report r;
  r.html =
      "<!DOCTYPE html>\n<html xmlns=\"http://www.w3.org/1999/xhtml\" lang=\"en\"><head><meta "
      "charset=\"utf-8\"/>"
      "<title>alcal calibration report</title><style>" +
      std::string(kStyle) + "</style></head><body><h1>alcal calibration report" +
      (in.robot_name.empty() ? "" : ": " + xml_escape(in.robot_name)) + "</h1>" + body +
      "</body></html>\n";
  r.json = json;
  return r;
}

}  // namespace alcal
