#pragma once
// The parts of the Python module alcal, one function per area; module.cpp calls them in order.
#include <pybind11/pybind11.h>

#include <functional>
#include <optional>
#include <string>

#include "alcal/experiment/optimizer.hpp"
#include "alcal/io/robot_source.hpp"
#include "alcal/io/scenario_file.hpp"
#include "alcal/select/query_selector.hpp"

namespace alcal::python {

namespace py = pybind11;

// A scenario and the file stem that names it in result tables (as `alcal calibrate --scenario`).
struct ScenarioHandle {
  Scenario scenario;
  std::string stem;
};

// A robot file by its extension (load_robot_source: TOML, or URDF with the chain from the link
// `base` to the link `tip`); errors name these keywords.
RobotSource robot_from_source(const std::string& path, const std::optional<std::string>& base,
                              const std::optional<std::string>& tip);
DhChain robot_from_file(const std::string& path, const std::optional<std::string>& base,
                        const std::optional<std::string>& tip);

// Runs check(); a library error about a field (FieldError) is rethrown naming the keyword
// that sets it (the settings table's flag without "--", '-' as '_').
void validate_naming_keywords(const std::function<void()>& check);

void bind_kinematics(py::module_& m);  // Robot, TrueRobot, Scenario, Identification, pose_errors
void bind_model(py::module_& m);       // Model, train, presets
void bind_select(py::module_& m);      // select, query
void bind_calibrate(py::module_& m);   // _calibrate (alcal.calibrate wraps it)
void bind_measure(py::module_& m);     // Cell, identify, eval (measurements in a sensor frame)

}  // namespace alcal::python
