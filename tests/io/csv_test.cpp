#include "alcal/io/csv.hpp"

#include <doctest/doctest.h>

#include "alcal/core/error.hpp"
#include "alcal/io/robot_file.hpp"
#include "test_support.hpp"

using namespace alcal;

namespace {
std::string csv_error(const std::string& text, ReadOptions opt = {}) {
  test::TempDir dir("csv");
  const std::string f = dir.file("in.csv");
  test::write_text(f, text);
  try {
    read_dataset(f, default_robot(), opt);
  } catch (const FileError& e) {
    std::string m = e.what();
    return m.substr(m.find("in.csv"));
  }
  return "no error";
}
const std::string kHeader = "q0,q1,q2,q3,q4,q5,q6\n";
}  // namespace

TEST_CASE("CSV reader errors name the file, line and column") {
  CHECK(csv_error("") == "in.csv: empty file (expected a header row and data)");
  CHECK(csv_error(kHeader) == "in.csv: no data rows after the header");
  CHECK(csv_error("1,2,3,4,5,6,7\n") ==
        "in.csv:1:1: missing header row (expected column names, found '1')");
  CHECK(csv_error(kHeader + "0,10,0,20,0,-10,0\n0,10,0\n") ==
        "in.csv:3: expected 7 columns, found 3");
  CHECK(csv_error(kHeader + "0,10,abc,20,0,-10,0\n") ==
        "in.csv:2:3: column 'q2': not a number: 'abc'");
  CHECK(csv_error(kHeader + "0,10,0,nan,0,-10,0\n") ==
        "in.csv:2:4: column 'q3': not a finite number: 'nan'");
  CHECK(csv_error(kHeader + "0,10,0,20,inf,-10,0\n") ==
        "in.csv:2:5: column 'q4': not a finite number: 'inf'");
  CHECK(csv_error(kHeader + "0,10,0,20,0,-10,50\n") ==
        "in.csv:2:7: column 'q6': angle 50 deg outside the limits [-19.8, 39.6]");
  // Its own type, so that a front end with a clamp option can say how to accept the angle.
  test::TempDir dir("csv-limits");
  test::write_text(dir.file("in.csv"), kHeader + "0,10,0,20,0,-10,50\n");
  CHECK_THROWS_AS(read_dataset(dir.file("in.csv"), default_robot()), AngleOutsideLimits);
  CHECK(csv_error("q0,q1,q2,q3,q4,q5,qq\n0,10,0,20,0,-10,0\n") ==
        "in.csv:1:7: expected column 'q6', found 'qq'");
  CHECK(csv_error(kHeader + "0,10,0,20,0,-10,0\n", {.require_labels = true})
            .starts_with("in.csv:1: a labeled set needs the 14 columns"));
}

TEST_CASE("--clamp accepts and clamps angles outside the limits") {
  test::TempDir dir("clamp");
  const std::string f = dir.file("in.csv");
  test::write_text(f, kHeader + "0,10,0,20,0,-10,50\n");
  const Dataset d = read_dataset(f, default_robot(), {.clamp = true});
  CHECK(d.Q(6, 0) == default_robot().upper()[6]);
}

TEST_CASE("datasets round-trip through CSV to the last bit") {
  test::TempDir dir("rt");
  const std::string f = dir.file("set.csv");
  Dataset d;
  d.Q = Eigen::MatrixXd(7, 2);
  d.Q << -1.0, 0.1, 1.2, 2.0, 0.4, 0.5, 0.6, 1.1, 0.3, -0.9, -1.2, -0.3, 0.1, 0.2;
  d.Q.row(5) = d.Q.row(5).cwiseMin(0.0);  // within the limits of q5
  d.Y = Eigen::MatrixXd::Random(7, 2);
  write_dataset(f, d);
  const Dataset r = read_dataset(f, default_robot(), {.require_labels = true});
  CHECK(r.Y == d.Y);
  CHECK((r.Q - d.Q).cwiseAbs().maxCoeff() < 1e-15);
}
