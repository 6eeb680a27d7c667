#pragma once
// Input checks shared by the pool and query-synthesis selectors.
#include <string>

#include "alcal/core/error.hpp"
#include "alcal/select/selector.hpp"

namespace alcal {

// `space` names where candidates come from in messages ("the pool", "the robot").
inline void check_selection_inputs(Method method, const SelectionInputs& in, Eigen::Index dof,
                                   const Eigen::VectorXd& input_scale, const std::string& space) {
  if (input_scale.size() && input_scale.size() != dof)
    throw ConfigError("input_scale has " + std::to_string(input_scale.size()) + " entries, " +
                      space + " " + std::to_string(dof) + " joints");
  if (in.labeled_Q && in.labeled_Q->cols() > 0) {
    if (in.labeled_Q->rows() != dof)
      throw ConfigError("the labeled set has " + std::to_string(in.labeled_Q->rows()) +
                        " joints, " + space + " " + std::to_string(dof));
    if (!in.measurements && (!in.labeled_Y || in.labeled_Y->cols() != in.labeled_Q->cols()))
      throw ConfigError("the labeled set needs a pose for every configuration");
  }
  if (needs_model(method)) {
    if (!in.model) throw ConfigError(to_string(method) + " needs a model (SelectionInputs::model)");
    if (in.model->joints() != dof)
      throw ConfigError("the model takes " + std::to_string(in.model->joints()) + " joints, " +
                        space + " has " + std::to_string(dof));
  }
  if (is_design_method(method) && in.kinematics && in.kinematics->dof() != dof)
    throw ConfigError("the kinematic model has " + std::to_string(in.kinematics->dof()) +
                      " joints, " + space + " " + std::to_string(dof));
  if (is_design_method(method) && in.model && in.model->joints() != dof)
    throw ConfigError("the model takes " + std::to_string(in.model->joints()) + " joints, " +
                      space + " has " + std::to_string(dof));
  if (is_design_method(method) && in.measurements && in.measurements->chain->dof() != dof)
    throw ConfigError("the measurement model's arm has " +
                      std::to_string(in.measurements->chain->dof()) + " joints, " + space + " " +
                      std::to_string(dof));
  if (method == Method::Igs && !in.labeler)
    throw ConfigError(
        "igs labels each pick at once and needs a labeler (SelectionInputs::labeler)");
}

}  // namespace alcal
