#pragma once
// A 6R industrial arm for the measurement tests (DH a, d, alpha of a typical 6-axis arm,
// joints within ±limit rad), as a DH table and in origin form (as a URDF would give it).
#include <vector>

#include "alcal/core/units.hpp"
#include "alcal/kinematics/serial_chain.hpp"

namespace alcal::test {

inline SerialChain six_axis_dh_arm(double limit = 2.5) {
  const double a[] = {150, 600, 120, 0, 0, 0}, d[] = {450, 0, 0, 640, 0, 100},
               alpha[] = {-90, 0, -90, 90, -90, 0};
  std::vector<ChainLink> links;
  for (int i = 0; i < 6; ++i) {
    ChainLink l;
    l.a = a[i];
    l.d = d[i];
    l.alpha = alpha[i] * kPi / 180;
    l.min = -limit;
    l.max = limit;
    links.push_back(l);
  }
  return SerialChain(links);
}

inline SerialChain six_axis_origin_arm(double limit = 2.5) {
  return origin_form(six_axis_dh_arm(limit));
}

}  // namespace alcal::test
