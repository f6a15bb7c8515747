// Axis-angle -> rotation matrix (Rodrigues), torch-free: the scalar twin of the
// torch pd::axis_angle_to_matrix (core/body/body_model.h), same formula and the
// same small-angle series, so the two cannot disagree (tests/core/geom checks it).
#pragma once
#include <array>
#include <cmath>

namespace pd {

// R = cos(t) I + (sin t / t) K + ((1 - cos t) / t^2) a a^T with K = [a]x, t = |a| (radians);
// a Taylor series below t^2 < 1e-6. Computed in double; row-major 3x3.
inline std::array<double, 9> axis_angle_to_matrix(double x, double y, double z) {
  const double t2 = x * x + y * y + z * z;
  double A, B;
  if (t2 < 1e-6) {
    A = 1.0 - t2 / 6.0 + t2 * t2 / 120.0;
    B = 0.5 - t2 / 24.0 + t2 * t2 / 720.0;
  } else {
    const double t = std::sqrt(t2);
    A = std::sin(t) / t;
    B = (1.0 - std::cos(t)) / t2;
  }
  const double C = 1.0 - B * t2;  // cos t
  return {C + B * x * x,     B * x * y - A * z, B * x * z + A * y,
          B * x * y + A * z, C + B * y * y,     B * y * z - A * x,
          B * x * z - A * y, B * y * z + A * x, C + B * z * z};
}

// Same for an axis-angle vector of any scalar type (float or double), aa[0..2].
template <class T>
std::array<double, 9> axis_angle_to_matrix(const T* aa) {
  return axis_angle_to_matrix(double(aa[0]), double(aa[1]), double(aa[2]));
}

}  // namespace pd
