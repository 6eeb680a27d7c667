#pragma once
// The order in which a chosen batch is measured: moving the arm costs time, so the same
// batch measured along a short route saves motion at no cost in accuracy
// (cost-sensitive active learning, Cunha et al. 2021).
#include <Eigen/Core>
#include <vector>

namespace alcal {

// Total joint travel Σ_i Σ_j |q_{i+1,j} - q_{i,j}| [rad] of visiting the columns of Q
// (dof × n) in `order` (empty: column order), starting from `start` when given.
double joint_travel(const Eigen::MatrixXd& Q, const std::vector<Eigen::Index>& order = {},
                    const Eigen::VectorXd* start = nullptr);

// The time [s] of that route when every joint moves at `speed` [rad/s] at once:
// Σ_i max_j |Δq_j| / speed.
double route_time(const Eigen::MatrixXd& Q, double speed,
                  const std::vector<Eigen::Index>& order = {},
                  const Eigen::VectorXd* start = nullptr);

// A short open route through the columns of Q (L1 joint distance), from `start` when
// given: exact (Held–Karp dynamic programming) for n <= exact_limit, otherwise the
// nearest-neighbour route improved by 2-opt until no exchange shortens it. Never longer
// than column order. Returns the visiting order.
std::vector<Eigen::Index> short_route(const Eigen::MatrixXd& Q,
                                      const Eigen::VectorXd* start = nullptr, int exact_limit = 10);

}  // namespace alcal
