#pragma once
// What a real cell measures: a target on the arm (a tracker's reflector, a camera's
// marker) seen in the sensor's own frame, one row per target per configuration.
// A row is a `point` (x, y, z) or a `pose` (x, y, z, qw, qx, qy, qz); one file holds
// one kind. The sensor frame and the targets' offsets are the cell (cell.hpp).
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace alcal {

enum class TargetKind : std::uint8_t { Point, Pose };

const char* target_kind_name(TargetKind kind);
// Rows of residual one observation of `kind` has: 3 (point) or 6 (position, rotation).
int residual_rows(TargetKind kind);

struct MeasurementSet {
  TargetKind kind = TargetKind::Point;
  Eigen::MatrixXd Q;          // dof × M joint values [rad]
  Eigen::MatrixXd Y;          // 3 × M (point) or 7 × M (pose) in the sensor frame [mm]
  std::vector<int> target;    // target id of each row
  std::vector<int> config;    // configuration id of each row (rows of one pose share it)
  std::vector<int> station;   // sensor station of each row (0 for one tracker placement)
  Eigen::VectorXd sigma_mm;   // per row; 0 where the file gives none
  Eigen::VectorXd sigma_deg;  // per row (pose targets); 0 where the file gives none
  std::vector<int> line;      // 1-based file line of each row (0 for rows made in memory)
  std::string source;         // the file, for messages

  Eigen::Index size() const { return Q.cols(); }
  int dof() const { return int(Q.rows()); }
  // "file:line" of row r.
  std::string where(Eigen::Index r) const;
};

// The rows `rows` of `m`, in that order.
MeasurementSet measurement_rows(const MeasurementSet& m, const std::vector<Eigen::Index>& rows);

// Appends the rows of `more` (of the same kind and joint count) to `to`.
void append_rows(MeasurementSet& to, const MeasurementSet& more);

// The distinct configuration ids in order of first appearance.
std::vector<int> configuration_ids(const MeasurementSet& m);

// The joint values (dof × n) of configurations `configs` (ids as in configuration_ids):
// those of each one's first row. Throws ConfigError for an id m does not have.
Eigen::MatrixXd configuration_joints(const MeasurementSet& m, const std::vector<int>& configs);

// The configuration ids of `log` whose joint values (within 1e-9 rad) are those of no row
// of `measured`: what is left to measure (ids differ between files, joint values do not).
std::vector<int> unmeasured_configurations(const MeasurementSet& log,
                                           const MeasurementSet& measured);

// The rows whose configuration is in `configs` (ids as in configuration_ids).
MeasurementSet measurement_configs(const MeasurementSet& m, const std::vector<int>& configs);

}  // namespace alcal
