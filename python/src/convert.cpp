#include "convert.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "alcal/core/error.hpp"

namespace alcal::python {

namespace {

std::string shape_text(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

template <class T>
void copy_scaled(const py::array& a, bool single, double scale, const std::string& name,
                 Eigen::MatrixXd& out) {
  const auto* base = static_cast<const char*>(a.data());
  const py::ssize_t row_stride = single ? 0 : a.strides(0), col_stride = a.strides(single ? 0 : 1);
  for (Eigen::Index r = 0; r < out.cols(); ++r)
    for (Eigen::Index c = 0; c < out.rows(); ++c) {
      const double v =
          static_cast<double>(*reinterpret_cast<const T*>(base + r * row_stride + c * col_stride));
      if (!std::isfinite(v))
        throw py::value_error(name + (single ? "" : " row " + std::to_string(r)) + " column " +
                              std::to_string(c) + ": not a finite number (" + std::to_string(v) +
                              ")");
      out(c, r) = v * scale;
    }
}

}  // namespace

Columns read_columns(py::handle obj, Eigen::Index width, const std::string& name, double scale,
                     bool allow_empty) {
  py::array a;
  if (py::isinstance<py::array>(obj)) {
    a = py::reinterpret_borrow<py::array>(obj);
  } else {
    try {
      a = py::module_::import("numpy").attr("asarray")(obj);
    } catch (py::error_already_set& e) {
      throw py::type_error(name + ": expected an array of numbers (" + std::string(e.what()) + ")");
    }
  }
  const char kind = a.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u')
    throw py::type_error(name +
                         ": expected real numbers (float64 or float32), got an array of dtype " +
                         std::string(py::str(a.dtype())));
  const std::string expected = name + ": expected shape (N, " + std::to_string(width) + ") or (" +
                               std::to_string(width) + ",), got ";
  if (a.ndim() != 1 && a.ndim() != 2) throw py::value_error(expected + shape_text(a));
  const bool single = a.ndim() == 1;
  const Eigen::Index rows = single ? 1 : a.shape(0), cols = a.shape(single ? 0 : 1);
  if (cols != width) throw py::value_error(expected + shape_text(a));
  if (rows == 0 && !allow_empty)
    throw py::value_error(name + ": no rows (shape " + shape_text(a) + ")");
  Columns out;
  out.single = single;
  out.values.resize(width, rows);
  if (py::array_t<double>::check_(a)) {
    copy_scaled<double>(a, single, scale, name, out.values);
  } else if (py::array_t<float>::check_(a)) {
    copy_scaled<float>(a, single, scale, name, out.values);
  } else {  // integers, float16, long double, another byte order: one explicit conversion
    const py::array converted = py::array_t<double, py::array::forcecast>::ensure(a);
    if (!converted) throw py::error_already_set();
    copy_scaled<double>(converted, single, scale, name, out.values);
  }
  return out;
}

Columns read_angles(py::handle obj, const DhChain& chain, const std::string& name, bool clamp) {
  Columns in = read_columns(obj, chain.dof(), name, kRadPerDeg);
  for (Eigen::Index r = 0; r < in.values.cols(); ++r)
    for (int j = 0; j < chain.dof(); ++j) {
      double& q = in.values(j, r);
      const double lo = chain.lower()[j], hi = chain.upper()[j];
      // The CSV reader's rule: 1e-9 rad absorbs the degree ↔ radian round trip at the limits.
      if ((q >= lo - 1e-9 && q <= hi + 1e-9) || clamp) {
        q = std::min(std::max(q, lo), hi);
        continue;
      }
      char msg[200];
      std::snprintf(msg, sizeof msg,
                    "column %d (q%d): angle %.6g deg outside the limits [%.6g, %.6g] of robot '%s'",
                    j, j, q / kRadPerDeg, lo / kRadPerDeg, hi / kRadPerDeg, chain.name().c_str());
      throw py::value_error(name + (in.single ? " " : " row " + std::to_string(r) + " ") + msg +
                            " (pass clamp=True to accept)");
    }
  return in;
}

Columns read_poses(py::handle obj, const std::string& name, bool allow_empty) {
  return read_columns(obj, 7, name, 1.0, allow_empty);
}

py::array to_rows(Eigen::MatrixXd&& m, bool single) {
  auto* owner = new Eigen::MatrixXd(std::move(m));
  py::capsule release(owner, [](void* p) { delete static_cast<Eigen::MatrixXd*>(p); });
  const py::ssize_t width = owner->rows(), n = owner->cols();
  constexpr py::ssize_t kSize = sizeof(double);
  if (single && n == 1) return py::array_t<double>({width}, {kSize}, owner->data(), release);
  return py::array_t<double>({n, width}, {width * kSize, kSize}, owner->data(), release);
}

py::array_t<std::int64_t> to_indices(const std::vector<Eigen::Index>& indices) {
  py::array_t<std::int64_t> out(py::ssize_t(indices.size()));
  auto v = out.mutable_unchecked<1>();
  for (std::size_t i = 0; i < indices.size(); ++i) v(py::ssize_t(i)) = std::int64_t(indices[i]);
  return out;
}

void check_python_signals() {
  if (PyErr_CheckSignals() != 0) throw py::error_already_set();
}

void register_error_translation() {
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const FileError& e) {
      PyErr_SetString(PyExc_OSError, e.what());
    } catch (const ConfigError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });
}

}  // namespace alcal::python
