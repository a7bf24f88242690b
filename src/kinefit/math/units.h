// Angle unit conversions, named by direction: x_deg * kRadPerDeg is radians, x_rad *
// kDegPerRad is degrees. The one definition of π in kinefit's headers (M_PI is POSIX, not
// C++; std::numbers needs C++20 and public headers stay C++17 for bench/simbody_baseline.cc).
#pragma once

namespace kinefit {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kRadPerDeg = kPi / 180.0;
inline constexpr double kDegPerRad = 180.0 / kPi;

}  // namespace kinefit
