#include "ui/pose_sliders.h"

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include <algorithm>
#include <cmath>

#include "core/geom/rotation.h"

namespace pd::ui {

namespace {
glm::mat3 rot_x(float a) { return glm::mat3(1, 0, 0, 0, std::cos(a), std::sin(a), 0, -std::sin(a), std::cos(a)); }
glm::mat3 rot_y(float a) { return glm::mat3(std::cos(a), 0, -std::sin(a), 0, 1, 0, std::sin(a), 0, std::cos(a)); }
glm::mat3 rot_z(float a) { return glm::mat3(std::cos(a), std::sin(a), 0, -std::sin(a), std::cos(a), 0, 0, 0, 1); }

glm::mat3 axis_angle_matrix(const std::array<float, 3>& aa) {
  const std::array<double, 9> R = axis_angle_to_matrix(aa.data());  // row-major; glm is [column][row]
  return glm::mat3(R[0], R[3], R[6], R[1], R[4], R[7], R[2], R[5], R[8]);
}
}  // namespace

std::array<float, 3> axis_angle_to_euler_deg(const std::array<float, 3>& aa) {
  const glm::mat3 m = axis_angle_matrix(aa);
  // glm is column-major: m[col][row]. R = Rx(a) Ry(b) Rz(c): R02 = sin b, R12 = -sin a cos b,
  // R22 = cos a cos b, R01 = -cos b sin c, R00 = cos b cos c.
  const float r02 = m[2][0], r12 = m[2][1], r22 = m[2][2], r01 = m[1][0], r00 = m[0][0];
  const float b = std::asin(std::clamp(r02, -1.0f, 1.0f));
  float a, c;
  if (std::abs(r02) < 0.99999f) {
    a = std::atan2(-r12, r22);
    c = std::atan2(-r01, r00);
  } else {  // gimbal lock: put everything into a
    a = std::atan2(m[1][2], m[1][1]);
    c = 0.0f;
  }
  return {glm::degrees(a), glm::degrees(b), glm::degrees(c)};
}

std::array<float, 3> euler_deg_to_axis_angle(const std::array<float, 3>& e) {
  const glm::mat3 m = rot_x(glm::radians(e[0])) * rot_y(glm::radians(e[1])) * rot_z(glm::radians(e[2]));
  glm::quat q = glm::normalize(glm::quat_cast(m));
  if (q.w < 0) q = -q;
  const float s = std::sqrt(std::max(0.0f, 1.0f - q.w * q.w));
  const float angle = 2.0f * std::acos(std::clamp(q.w, -1.0f, 1.0f));
  if (s < 1e-7f) return {0.0f, 0.0f, 0.0f};
  return {q.x / s * angle, q.y / s * angle, q.z / s * angle};
}

}  // namespace pd::ui
