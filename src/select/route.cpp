#include "alcal/select/route.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "alcal/core/error.hpp"

namespace alcal {

namespace {

std::vector<Eigen::Index> identity_order(Eigen::Index n) {
  std::vector<Eigen::Index> o(static_cast<std::size_t>(n));
  std::iota(o.begin(), o.end(), Eigen::Index(0));
  return o;
}

// Distances between columns (and from the start, index n) in the L1 joint metric.
Eigen::MatrixXd distance_matrix(const Eigen::MatrixXd& Q, const Eigen::VectorXd* start) {
  const Eigen::Index n = Q.cols();
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(n + 1, n + 1);
  for (Eigen::Index a = 0; a < n; ++a) {
    for (Eigen::Index b = a + 1; b < n; ++b)
      D(a, b) = D(b, a) = (Q.col(a) - Q.col(b)).cwiseAbs().sum();
    if (start) D(n, a) = D(a, n) = (Q.col(a) - *start).cwiseAbs().sum();
  }
  return D;
}

double path_length(const Eigen::MatrixXd& D, const std::vector<Eigen::Index>& o, bool from_start) {
  const Eigen::Index n = D.rows() - 1;
  double s = from_start && !o.empty() ? D(n, o.front()) : 0;
  for (std::size_t i = 1; i < o.size(); ++i) s += D(o[i - 1], o[i]);
  return s;
}

// Held–Karp over subsets: best[mask][last] = shortest path visiting mask, ending at last.
std::vector<Eigen::Index> exact_route(const Eigen::MatrixXd& D, bool from_start) {
  const int n = int(D.rows()) - 1;
  const std::size_t full = std::size_t(1) << n;
  std::vector<double> best(full * std::size_t(n), std::numeric_limits<double>::infinity());
  std::vector<int> prev(full * std::size_t(n), -1);
  for (int i = 0; i < n; ++i)
    best[(std::size_t(1) << i) * std::size_t(n) + std::size_t(i)] = from_start ? D(n, i) : 0;
  for (std::size_t mask = 1; mask < full; ++mask)
    for (int last = 0; last < n; ++last) {
      const double here = best[mask * std::size_t(n) + std::size_t(last)];
      if (!(mask & (std::size_t(1) << last)) || here == std::numeric_limits<double>::infinity())
        continue;
      for (int next = 0; next < n; ++next) {
        if (mask & (std::size_t(1) << next)) continue;
        const std::size_t m2 = mask | (std::size_t(1) << next);
        const double v = here + D(last, next);
        double& slot = best[m2 * std::size_t(n) + std::size_t(next)];
        if (v < slot) slot = v, prev[m2 * std::size_t(n) + std::size_t(next)] = last;
      }
    }
  int last = 0;
  for (int i = 1; i < n; ++i)
    if (best[(full - 1) * std::size_t(n) + std::size_t(i)] <
        best[(full - 1) * std::size_t(n) + std::size_t(last)])
      last = i;
  std::vector<Eigen::Index> order;
  std::size_t mask = full - 1;
  while (last >= 0) {
    order.push_back(last);
    const int p = prev[mask * std::size_t(n) + std::size_t(last)];
    mask &= ~(std::size_t(1) << last);
    last = p;
  }
  std::reverse(order.begin(), order.end());
  return order;
}

std::vector<Eigen::Index> heuristic_route(const Eigen::MatrixXd& D, bool from_start) {
  const Eigen::Index n = D.rows() - 1;
  std::vector<Eigen::Index> order;
  std::vector<char> used(static_cast<std::size_t>(n), 0);
  Eigen::Index at = from_start ? n : 0;
  if (!from_start) order.push_back(0), used[0] = 1;
  while (Eigen::Index(order.size()) < n) {
    Eigen::Index best = -1;
    for (Eigen::Index c = 0; c < n; ++c)
      if (!used[std::size_t(c)] && (best < 0 || D(at, c) < D(at, best))) best = c;
    used[std::size_t(best)] = 1;
    order.push_back(best);
    at = best;
  }
  // 2-opt on the open path: reversing order[i..j] replaces edges (i-1,i) and (j,j+1).
  bool improved = true;
  while (improved) {
    improved = false;
    for (std::size_t i = 0; i + 1 < order.size(); ++i)
      for (std::size_t j = i + 1; j < order.size(); ++j) {
        const bool has_prev = i > 0 || from_start;
        const Eigen::Index p = i > 0 ? order[i - 1] : n;
        const double before = (has_prev ? D(p, order[i]) : 0) +
                              (j + 1 < order.size() ? D(order[j], order[j + 1]) : 0);
        const double after = (has_prev ? D(p, order[j]) : 0) +
                             (j + 1 < order.size() ? D(order[i], order[j + 1]) : 0);
        if (after < before - 1e-12) {
          std::reverse(order.begin() + std::ptrdiff_t(i), order.begin() + std::ptrdiff_t(j) + 1);
          improved = true;
        }
      }
  }
  return order;
}

}  // namespace

double joint_travel(const Eigen::MatrixXd& Q, const std::vector<Eigen::Index>& order,
                    const Eigen::VectorXd* start) {
  const auto o = order.empty() ? identity_order(Q.cols()) : order;
  double s = 0;
  for (std::size_t i = 0; i < o.size(); ++i) {
    if (i == 0 && !start) continue;
    const Eigen::VectorXd from = i == 0 ? *start : Eigen::VectorXd(Q.col(o[i - 1]));
    s += (Q.col(o[i]) - from).cwiseAbs().sum();
  }
  return s;
}

double route_time(const Eigen::MatrixXd& Q, double speed, const std::vector<Eigen::Index>& order,
                  const Eigen::VectorXd* start) {
  if (!(speed > 0)) throw ConfigError("route_time: joint speed must be > 0");
  const auto o = order.empty() ? identity_order(Q.cols()) : order;
  double s = 0;
  for (std::size_t i = 0; i < o.size(); ++i) {
    if (i == 0 && !start) continue;
    const Eigen::VectorXd from = i == 0 ? *start : Eigen::VectorXd(Q.col(o[i - 1]));
    s += (Q.col(o[i]) - from).cwiseAbs().maxCoeff() / speed;
  }
  return s;
}

std::vector<Eigen::Index> short_route(const Eigen::MatrixXd& Q, const Eigen::VectorXd* start,
                                      int exact_limit) {
  const Eigen::Index n = Q.cols();
  if (n <= 1) return identity_order(n);
  if (start && start->size() != Q.rows())
    throw ConfigError("short_route: the start has the wrong number of joints");
  const Eigen::MatrixXd D = distance_matrix(Q, start);
  auto route = n <= std::min(exact_limit, 20) ? exact_route(D, start != nullptr)
                                              : heuristic_route(D, start != nullptr);
  const auto given = identity_order(n);
  if (path_length(D, given, start != nullptr) < path_length(D, route, start != nullptr))
    route = given;
  return route;
}

}  // namespace alcal
