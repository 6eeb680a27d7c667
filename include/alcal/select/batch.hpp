#pragma once
// Measuring a chosen batch, the same for `alcal select` and the calibration loop: the
// order the arm visits it in, and the labels the selector did not take while picking.
#include <Eigen/Core>

#include "alcal/select/labeler.hpp"
#include "alcal/select/selector.hpp"

namespace alcal {

// The batch in the order of a short route (short_route) from `start` when given.
Selection along_short_route(Selection s, const Eigen::VectorXd* start);

// Labels every pick with `labeler` unless the selector labeled them while selecting
// (iGS: each label enters the next pick's distances).
void label_selection(Selection& s, Labeler& labeler);

}  // namespace alcal
