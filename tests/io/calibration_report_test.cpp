#include "alcal/io/calibration_report.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>

#include "alcal/core/rng.hpp"
#include "alcal/io/robot_file.hpp"
#include "alcal/kinematics/sampling.hpp"
#include "alcal/measure/cell_identification.hpp"

using namespace alcal;

namespace {

std::string four_digits(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

// A noise-free tracker log of a perturbed iCub arm through one reflector.
MeasurementSet tracker_log(const SerialChain& truth, const SensorCell& cell, int n, Rng& rng) {
  MeasurementSet m;
  m.source = "log.csv";
  m.Q = sample_configurations(truth, n, rng);
  m.Y.resize(3, n);
  const Pose sensor = cell.stations.front().base_from_sensor.inverse();
  for (Eigen::Index r = 0; r < n; ++r) {
    m.Y.col(r) =
        sensor.act(predicted_in_base(cell.targets.front(), truth.forward(m.Q.col(r).data())).t);
    m.target.push_back(0);
    m.config.push_back(int(r));
    m.station.push_back(0);
  }
  m.sigma_mm = m.sigma_deg = Eigen::VectorXd::Zero(n);
  return m;
}

}  // namespace

TEST_CASE("the report carries the errors, the identification and the winners of its inputs") {
  const SerialChain nominal = load_robot(ALCAL_DATA_DIR "/icub_right_arm.toml");
  Rng rng(3);
  const SerialChain truth = perturb(nominal, {1, 1, 0.3, 0.3}, rng);
  SensorCell cell;
  cell.stations.emplace_back();
  cell.stations[0].base_from_sensor.t = Eigen::Vector3d(2000, -800, 500);
  cell.targets.emplace_back();
  cell.targets[0].offset.t = Eigen::Vector3d(30, 20, 40);
  const MeasurementSet m = tracker_log(truth, cell, 80, rng);
  const CellIdentificationResult id = identify_with_cell(nominal, m, unknown_cell(m));
  CellIdentificationOptions hold;
  hold.hold_kinematics = true;
  const CellIdentificationResult fitted = identify_with_cell(nominal, m, unknown_cell(m), hold);

  ReportInputs in;
  in.robot_name = "icub";
  in.measurements = m;
  in.lower = nominal.lower();
  in.upper = nominal.upper();
  in.before = target_errors(nominal.forward_batch(m.Q), m, fitted.cell);
  in.after = target_errors(id.chain.forward_batch(m.Q), m, id.cell);
  in.observability = parse_json(R"({"rank": 31, "parameters": 31, "condition_number": 115.5,
    "o1": 0.04, "singular_values": [3, 1, 0.5],
    "unidentifiable_directions": [{"link1.d": 0.71, "link2.d": 0.71}],
    "parameters_detail": [{"name": "link3.a", "block": "kinematic", "role": "estimated",
      "identifiable": true, "change": -0.5, "std": 0.01},
      {"name": "link0.theta", "block": "kinematic", "role": "held: gauge"}]})",
                                "observability");
  // Results of two methods at two pose counts: the winner at each is the lower mean.
  for (int rep = 0; rep < 2; ++rep)
    for (const auto& [method, err] : {std::pair{"random", 1.0}, std::pair{"gsx", 1.5}})
      for (int n : {25, 50}) {
        ResultRow row;
        row.key.method = method;
        row.key.mode = "pool";
        row.key.scenario = "s";
        row.key.model = "dh";
        row.record.repetition = rep;
        row.record.n_train = n;
        row.record.errors.position_mm = (n == 25 ? err : 3 - err) + 0.1 * rep;
        in.results.push_back(row);
      }
  const Report r = make_report(in);
  const JsonValue j = parse_json(r.json, "report.json");
  const auto before = summarize_target_errors(*in.before, m);
  const auto after = summarize_target_errors(*in.after, m);
  const JsonValue& errors = *j.find("errors");
  CHECK(errors.find("before")->items.back().find("mean_mm")->number == before.back().mean_mm);
  CHECK(errors.find("after")->items.back().find("max_mm")->number == after.back().max_mm);
  CHECK(j.find("row_errors_mm")->find("after")->items.size() == 80);
  // The HTML's table carries the same values.
  CHECK(r.html.find("<td>" + four_digits(before.back().mean_mm) + "</td>") != std::string::npos);
  CHECK(r.html.find("<td>" + four_digits(before.back().p95_mm) + "</td>") != std::string::npos);
  // A noise-free recovery says so.
  CHECK(after.back().max_mm < 1e-6);
  CHECK(j.find("summary")->text.find("below 1e-6 mm") != std::string::npos);
  CHECK(r.html.find("below 1e-6 mm") != std::string::npos);
  // Identification: the numbers of the observability report, the held parameter as held.
  CHECK(j.find("identification")->find("condition_number")->number == 115.5);
  CHECK(r.html.find("0.71·link1.d") != std::string::npos);
  CHECK(r.html.find("<td>held</td>") != std::string::npos);
  // Winners: random at 25 poses (1.05 against 1.55), gsx at 50 (1.55 against 2.05).
  const JsonValue& winners = *j.find("winners");
  REQUIRE(winners.items.size() == 2);
  CHECK(winners.items[0].find("method")->text == "random");
  CHECK(winners.items[1].find("method")->text == "gsx");
  CHECK(winners.items[1].find("position_mm")->number == doctest::Approx(1.55));
  // Nothing is loaded from anywhere.
  CHECK(r.html.find("src=\"http") == std::string::npos);
  CHECK(r.html.find("href=\"http") == std::string::npos);
  CHECK(r.html.find("<script") == std::string::npos);
}

TEST_CASE("a report of nothing and malformed JSON are errors that say so") {
  CHECK_THROWS_WITH_AS(make_report({}), doctest::Contains("nothing to report"), ConfigError);
  CHECK_THROWS_WITH_AS(parse_json("{\"a\": [1, 2}", "x.json"), doctest::Contains("x.json: byte"),
                       FileError);
}
