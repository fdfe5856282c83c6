#pragma once
// Small helpers shared by the geometry sources (not installed, not part of the API).
#include <cmath>
#include <sstream>
#include <string>

namespace aeroptam {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kDegToRad = kPi / 180.0;
inline constexpr double kRadToDeg = 180.0 / kPi;

/// Shortest round-trip-ish text of a double for error messages ("1.5", "nan", "1e-06").
inline std::string fmt_double(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

}  // namespace aeroptam
