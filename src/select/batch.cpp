#include "alcal/select/batch.hpp"

#include <cstddef>

#include "alcal/select/route.hpp"

namespace alcal {

Selection along_short_route(Selection s, const Eigen::VectorXd* start) {
  const auto order = short_route(s.Q, start);
  Selection r = s;
  for (std::size_t j = 0; j < order.size(); ++j) {
    r.indices[j] = s.indices[std::size_t(order[j])];
    r.Q.col(Eigen::Index(j)) = s.Q.col(order[j]);
    if (s.Y.cols() == s.Q.cols()) r.Y.col(Eigen::Index(j)) = s.Y.col(order[j]);
  }
  return r;
}

void label_selection(Selection& s, Labeler& labeler) {
  if (s.Y.cols() == s.Q.cols()) return;
  s.Y.resize(7, s.Q.cols());
  for (Eigen::Index j = 0; j < s.Q.cols(); ++j)
    s.Y.col(j) = labeler.label(s.indices[std::size_t(j)], s.Q.col(j).data());
}

}  // namespace alcal
