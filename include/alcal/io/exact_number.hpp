#pragma once
// Numbers as text that reads back to the same double, so equal runs write equal bytes.
#include <string>

namespace alcal {

// `v` in %.17g ("nan", "inf" and "-inf" for the values that are not finite).
std::string exact_number(double v);

}  // namespace alcal
