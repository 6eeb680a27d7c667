#pragma once
// Unit conversions shared by the files that read and write angles in degrees.

namespace alcal {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kDeg = kPi / 180.0;  // one degree in radians

}  // namespace alcal
