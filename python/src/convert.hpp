#pragma once
// NumPy arrays in and out of the engine, and the engine's errors as Python exceptions.
//
// The engine keeps one configuration or pose per column (dof × N, 7 × N, column-major);
// NumPy users keep one per row (N × dof, C order). The two layouts are the same bytes, so
// results leave the engine without a copy (the Eigen matrix is moved into the array's
// owner). Inputs are read once into the engine's matrix: that pass also converts degrees
// to radians (as the CSV reader does), float32 to float64, any strides or byte order,
// and checks that every value is finite.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "alcal/kinematics/dh_chain.hpp"

namespace alcal::python {

namespace py = pybind11;

// Degrees → radians exactly as the CSV reader multiplies (so arrays and files agree to the bit).
inline constexpr double kRadPerDeg = 3.14159265358979323846 / 180.0;

// Rows of an input array as engine columns.
struct Columns {
  Eigen::MatrixXd values;  // width × N
  bool single = false;     // the input was one row, shape (width,)
};

// Reads a (N, width) or (width,) array of real numbers (or anything numpy.asarray turns
// into one), times `scale`. Throws TypeError for non-real dtypes and ValueError naming
// `name` for a wrong shape, no rows (unless allow_empty) or a non-finite value.
Columns read_columns(py::handle array, Eigen::Index width, const std::string& name,
                     double scale = 1.0, bool allow_empty = false);

// Joint angles [deg] → [rad], checked against the chain's limits as the CSV reader
// checks them (1e-9 rad tolerance, values within it snapped to the limit); `clamp`
// clamps instead of rejecting.
Columns read_angles(py::handle array, const DhChain& chain, const std::string& name,
                    bool clamp = false);

// Poses (N, 7) or (7,): x, y, z [mm], qw, qx, qy, qz.
Columns read_poses(py::handle array, const std::string& name, bool allow_empty = false);

// A width × N matrix as a (N, width) array (or (width,) when single) that owns the
// matrix's buffer: no copy.
py::array to_rows(Eigen::MatrixXd&& m, bool single = false);

py::array_t<std::int64_t> to_indices(const std::vector<Eigen::Index>& indices);

// Raises KeyboardInterrupt (and the like) pending in Python. Needs the GIL.
void check_python_signals();

// FileError → OSError, ConfigError → ValueError, with the engine's message.
void register_error_translation();

// A value from a settings dict or keyword, with a TypeError naming `key` when it has the wrong
// type.
template <class T>
T setting_cast(py::handle value, const std::string& key, const char* expected) {
  try {
    return value.cast<T>();
  } catch (const py::cast_error&) {
    throw py::type_error(key + ": expected " + std::string(expected) + ", got " +
                         std::string(py::str(py::type::handle_of(value).attr("__name__"))));
  }
}

}  // namespace alcal::python
