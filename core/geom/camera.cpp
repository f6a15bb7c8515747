#include "core/geom/camera.h"

#include <cmath>

#include <nlohmann/json.hpp>

#include "core/util/error.h"

namespace pd {

Camera Camera::front_view(int width, int height, double focal, double depth) {
  Camera c;
  c.width = width;
  c.height = height;
  c.fx = c.fy = focal;
  c.cx = 0.5 * width;
  c.cy = 0.5 * height;
  c.R = {1, 0, 0, 0, -1, 0, 0, 0, -1};
  c.t = {0, 0, depth};
  return c;
}

Camera Camera::orbit_view(int width, int height, const std::array<double, 3>& target, double extent_m, double yaw_deg,
                          double elevation_deg, double fill, double focal) {
  Camera c = front_view(width, height, focal, 0.0);
  const double d = focal * extent_m / (fill * height);
  const double yaw = yaw_deg * M_PI / 180.0, el = elevation_deg * M_PI / 180.0;
  const std::array<double, 3> fwd{-std::sin(yaw) * std::cos(el), -std::sin(el), -std::cos(yaw) * std::cos(el)};
  // right = forward x up(+Y), down = forward x right: rows of world -> camera.
  std::array<double, 3> right{-fwd[2], 0.0, fwd[0]};
  const double rn = std::hypot(right[0], right[2]);
  right = rn > 1e-12 ? std::array<double, 3>{right[0] / rn, 0.0, right[2] / rn} : std::array<double, 3>{1, 0, 0};
  const std::array<double, 3> down{fwd[1] * right[2] - fwd[2] * right[1], fwd[2] * right[0] - fwd[0] * right[2],
                                   fwd[0] * right[1] - fwd[1] * right[0]};
  c.R = {right[0], right[1], right[2], down[0], down[1], down[2], fwd[0], fwd[1], fwd[2]};
  const std::array<double, 3> pos{target[0] - d * fwd[0], target[1] - d * fwd[1], target[2] - d * fwd[2]};
  for (int i = 0; i < 3; ++i) c.t[i] = -(c.R[3 * i] * pos[0] + c.R[3 * i + 1] * pos[1] + c.R[3 * i + 2] * pos[2]);
  return c;
}

std::array<double, 3> Camera::to_camera(const std::array<double, 3>& X) const {
  return {R[0] * X[0] + R[1] * X[1] + R[2] * X[2] + t[0], R[3] * X[0] + R[4] * X[1] + R[5] * X[2] + t[1],
          R[6] * X[0] + R[7] * X[1] + R[8] * X[2] + t[2]};
}

std::array<double, 3> Camera::project(const std::array<double, 3>& X) const {
  auto c = to_camera(X);
  return {fx * c[0] / c[2] + cx, fy * c[1] / c[2] + cy, c[2]};
}

std::array<double, 3> Camera::unproject(double u, double v, double z_cam) const {
  const double c[3] = {(u - cx) / fx * z_cam - t[0], (v - cy) / fy * z_cam - t[1], z_cam - t[2]};
  return {R[0] * c[0] + R[3] * c[1] + R[6] * c[2], R[1] * c[0] + R[4] * c[1] + R[7] * c[2],
          R[2] * c[0] + R[5] * c[1] + R[8] * c[2]};
}

Camera Camera::transformed(double scale, double dx, double dy, int new_width, int new_height) const {
  Camera c = *this;
  c.fx *= scale;
  c.fy *= scale;
  c.cx = scale * cx + dx;
  c.cy = scale * cy + dy;
  c.width = new_width;
  c.height = new_height;
  return c;
}

nlohmann::json camera_to_json(const Camera& c) {
  return {{"width", c.width}, {"height", c.height}, {"fx", c.fx}, {"fy", c.fy}, {"cx", c.cx},
          {"cy", c.cy},       {"R", c.R},           {"t", c.t},   {"convention", "opencv: X_cam = R X_world + t"}};
}

Camera camera_from_json(const nlohmann::json& j, const std::string& where) {
  Camera c;
  try {
    c.width = j.at("width").get<int>();
    c.height = j.at("height").get<int>();
    c.fx = j.at("fx").get<double>();
    c.fy = j.at("fy").get<double>();
    c.cx = j.at("cx").get<double>();
    c.cy = j.at("cy").get<double>();
    c.R = j.at("R").get<std::array<double, 9>>();
    c.t = j.at("t").get<std::array<double, 3>>();
  } catch (const std::exception& e) {
    throw_error(where, std::string("bad camera (expected width, height, fx, fy, cx, cy, R[9], t[3]): ") + e.what());
  }
  if (c.width <= 0 || c.height <= 0 || !(c.fx > 0) || !(c.fy > 0)) throw_error(where, "camera size and focal must be positive");
  return c;
}

}  // namespace pd
