#include "alcal/io/exact_number.hpp"

#include <cstdio>

namespace alcal {

std::string exact_number(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

}  // namespace alcal
