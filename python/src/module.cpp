// The Python module alcal._alcal (the package alcal re-exports it).
#include "alcal/version.hpp"
#include "bindings.hpp"
#include "convert.hpp"

PYBIND11_MODULE(_alcal, m) {
  m.doc() = "alcal's C++ engine: robots, models, selectors and the calibration loop.";
  m.attr("__version__") = ALCAL_VERSION;
  alcal::python::register_error_translation();
  alcal::python::bind_kinematics(m);
  alcal::python::bind_model(m);
  alcal::python::bind_select(m);
  alcal::python::bind_calibrate(m);
  alcal::python::bind_measure(m);
}
