#pragma once
// CSV files with a header row: configurations (q0..q{n-1}, degrees), poses
// (x,y,z [mm], qw,qx,qy,qz) and labeled sets (a configuration then its pose).
// Readers name the file, line and column of every error; writers round-trip doubles
// (%.17g) and write atomically.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "alcal/core/error.hpp"
#include "alcal/kinematics/dh_chain.hpp"

namespace alcal {

// A parsed table: header names and the values, one column of `values` per data row.
struct CsvTable {
  std::vector<std::string> header;
  Eigen::MatrixXd values;  // header.size() × rows
  std::vector<int> lines;  // 1-based file line of each data row
};

// Parses CSV text; every cell must be a finite number. `source` names the file in errors.
CsvTable parse_csv(const std::string& text, const std::string& source);
CsvTable read_csv(const std::string& path);

std::vector<std::string> config_columns(int dof);  // q0..q{dof-1}
std::vector<std::string> pose_columns();           // x,y,z,qw,qx,qy,qz

// A set of configurations [rad] (dof × N) and optionally their poses (7 × N).
struct Dataset {
  Eigen::MatrixXd Q;
  Eigen::MatrixXd Y;  // empty (0 × 0) for an unlabeled set
  Eigen::Index size() const { return Q.cols(); }
  bool labeled() const { return Y.cols() == Q.cols() && Y.rows() == 7; }
};

// An angle outside the joint limits (a FileError naming file:line:column); callers that
// offer ReadOptions::clamp to their users can catch it to say how to accept such angles.
struct AngleOutsideLimits : FileError {
  using FileError::FileError;
};

struct ReadOptions {
  bool require_labels = false;  // the file must be a labeled set
  bool clamp = false;           // clamp angles outside the limits instead of rejecting them
};

// Reads a configuration file or a labeled file for `chain`: the header must start with
// q0..q{dof-1}; a labeled file continues with x..qz. Angles in degrees in the file.
// Throws FileError naming file:line:column for a bad header, a wrong column count, a
// non-numeric or non-finite cell, an angle outside the limits, or an empty file.
Dataset read_dataset(const std::string& path, const DhChain& chain, const ReadOptions& opt = {});
// The same from CSV text; `source` names it in errors.
Dataset parse_dataset(const std::string& text, const std::string& source, const DhChain& chain,
                      const ReadOptions& opt = {});

// Formats columns of `values` (one column per row of output) under `header`, %.17g.
std::string format_csv(const std::vector<std::string>& header, const Eigen::MatrixXd& values);

// The CSV text of a dataset (degrees in the file); labeled when Y is present.
std::string format_dataset(const Dataset& data);
// Writes a dataset (degrees in the file) atomically; labeled when Y is present.
void write_dataset(const std::string& path, const Dataset& data);

}  // namespace alcal
