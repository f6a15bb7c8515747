#include "render/camera.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace pd::render {

glm::mat3 rotation_matrix(const Camera& c) {
  glm::mat3 R;
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) R[k][r] = static_cast<float>(c.R[r * 3 + k]);  // glm: [column][row]
  return R;
}

glm::vec3 translation(const Camera& c) {
  return {static_cast<float>(c.t[0]), static_cast<float>(c.t[1]), static_cast<float>(c.t[2])};
}

void set_pose(Camera& c, const glm::mat3& R, const glm::vec3& t) {
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) c.R[r * 3 + k] = R[k][r];
  c.t = {t.x, t.y, t.z};
}

glm::vec2 project(const Camera& c, const glm::vec3& world) {
  const std::array<double, 3> p = c.project({world.x, world.y, world.z});
  return {static_cast<float>(p[0]), static_cast<float>(p[1])};
}

glm::vec3 camera_position(const Camera& c) { return -glm::transpose(rotation_matrix(c)) * translation(c); }

glm::mat4 view_matrix(const Camera& c) {
  glm::mat4 m(rotation_matrix(c));
  m[3] = glm::vec4(translation(c), 1.0f);
  return m;
}

// clip.x = (2fx/W) X + ((2cx+1)/W - 1) Z   (pixel centre u = fx X/Z + cx -> edge u + 0.5)
// clip.y = -(2fy/H) Y + (1 - (2cy+1)/H) Z  (y down in the image, up in NDC)
// clip.z = A Z + B with Z = near -> -1, Z = far -> +1;  clip.w = Z.
glm::mat4 projection_matrix(const Camera& c, float n, float f) {
  const float W = static_cast<float>(c.width), H = static_cast<float>(c.height);
  const float fx = static_cast<float>(c.fx), fy = static_cast<float>(c.fy);
  const float cx = static_cast<float>(c.cx), cy = static_cast<float>(c.cy);
  glm::mat4 p(0.0f);
  p[0][0] = 2.0f * fx / W;
  p[2][0] = (2.0f * cx + 1.0f) / W - 1.0f;
  p[1][1] = -2.0f * fy / H;
  p[2][1] = 1.0f - (2.0f * cy + 1.0f) / H;
  p[2][2] = (f + n) / (f - n);
  p[3][2] = -2.0f * f * n / (f - n);
  p[2][3] = 1.0f;
  return p;
}

Camera fit_to_viewport(const Camera& c, int vw, int vh, glm::vec4* image_rect) {
  const float fx = static_cast<float>(c.fx), fy = static_cast<float>(c.fy);
  const float cx = static_cast<float>(c.cx), cy = static_cast<float>(c.cy);
  const float s = std::min(static_cast<float>(vw) / c.width, static_cast<float>(vh) / c.height);
  const float ox = 0.5f * (vw - s * c.width), oy = 0.5f * (vh - s * c.height);
  Camera v = c;
  v.width = vw;
  v.height = vh;
  v.fx = s * fx;
  v.fy = s * fy;
  // Pixel-edge coordinates scale; centres sit half a pixel inside the edges.
  v.cx = s * (cx + 0.5f) + ox - 0.5f;
  v.cy = s * (cy + 0.5f) + oy - 0.5f;
  if (image_rect) *image_rect = {ox, oy, ox + s * c.width, oy + s * c.height};
  return v;
}

Camera OrbitCamera::pinhole(int width, int height) const {
  Camera c;
  c.width = std::max(width, 1);
  c.height = std::max(height, 1);
  const float half = glm::radians(std::clamp(fov_y_deg, 5.0f, 120.0f)) * 0.5f;
  const float fy = 0.5f * c.height / std::tan(half);
  c.fy = c.fx = fy;
  c.cx = 0.5f * (c.width - 1);
  c.cy = 0.5f * (c.height - 1);
  const float yaw = glm::radians(yaw_deg), pitch = glm::radians(std::clamp(pitch_deg, -89.0f, 89.0f));
  const glm::vec3 eye = target + distance * glm::vec3(std::sin(yaw) * std::cos(pitch), std::sin(pitch),
                                                       std::cos(yaw) * std::cos(pitch));
  const glm::vec3 z = glm::normalize(target - eye);
  const glm::vec3 x = glm::normalize(glm::cross(z, glm::vec3(0.0f, 1.0f, 0.0f)));
  const glm::vec3 y = glm::cross(z, x);
  const glm::mat3 R = glm::transpose(glm::mat3(x, y, z));  // rows x, y, z
  set_pose(c, R, -(R * eye));
  return c;
}

void OrbitCamera::orbit(float dx_px, float dy_px) {
  yaw_deg = std::fmod(yaw_deg - 0.4f * dx_px, 360.0f);
  pitch_deg = std::clamp(pitch_deg + 0.4f * dy_px, -89.0f, 89.0f);
}

void OrbitCamera::pan(float dx_px, float dy_px, int viewport_height) {
  const Camera c = pinhole(100, std::max(viewport_height, 1));
  const float metres_per_px = distance / static_cast<float>(c.fy);
  const glm::mat3 Rt = glm::transpose(rotation_matrix(c));
  const glm::vec3 x = Rt[0], y = Rt[1];
  target -= (x * dx_px + y * dy_px) * metres_per_px;
}

void OrbitCamera::zoom(float wheel_steps) {
  distance = std::clamp(distance * std::pow(0.9f, wheel_steps), 0.1f, 100.0f);
}

void OrbitCamera::frame(const glm::vec3& lo, const glm::vec3& hi, float aspect, float margin) {
  target = 0.5f * (lo + hi);
  const glm::vec3 half = 0.5f * (hi - lo);
  const float tan_half = std::tan(glm::radians(fov_y_deg) * 0.5f);
  const float across = std::max(half.x, half.z);
  distance = margin * std::max(half.y / tan_half, across / (tan_half * std::max(aspect, 0.1f))) + across;
}

}  // namespace pd::render
