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

Camera Camera::look_at(int width, int height, double focal, const std::array<double, 3>& eye,
                       const std::array<double, 3>& target) {
  Camera c = front_view(width, height, focal);
  auto normalised = [](std::array<double, 3> a) {
    const double l = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    if (!(l > 1e-12)) throw_error("Camera::look_at", "eye and target must differ and the view must not be vertical");
    return std::array<double, 3>{a[0] / l, a[1] / l, a[2] / l};
  };
  auto cross = [](const std::array<double, 3>& a, const std::array<double, 3>& b) {
    return std::array<double, 3>{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
  };
  const auto z = normalised({target[0] - eye[0], target[1] - eye[1], target[2] - eye[2]});
  const auto x = normalised(cross(z, {0.0, 1.0, 0.0}));
  const auto y = cross(z, x);
  c.R = {x[0], x[1], x[2], y[0], y[1], y[2], z[0], z[1], z[2]};
  for (int r = 0; r < 3; ++r) c.t[r] = -(c.R[3 * r] * eye[0] + c.R[3 * r + 1] * eye[1] + c.R[3 * r + 2] * eye[2]);
  return c;
}

Camera Camera::orbit_view(int width, int height, const std::array<double, 3>& target, double extent_m, double yaw_deg,
                          double elevation_deg, double fill, double focal) {
  const double d = focal * extent_m / (fill * height);
  const double yaw = yaw_deg * M_PI / 180.0, el = elevation_deg * M_PI / 180.0;
  const std::array<double, 3> eye{target[0] + d * std::sin(yaw) * std::cos(el), target[1] + d * std::sin(el),
                                  target[2] + d * std::cos(yaw) * std::cos(el)};
  return look_at(width, height, focal, eye, target);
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

Camera Camera::resized(int new_width, int new_height) const {
  const double kx = double(new_width) / width, ky = double(new_height) / height;
  Camera c = *this;
  c.fx *= kx;
  c.fy *= ky;
  c.cx = (cx + 0.5) * kx - 0.5;
  c.cy = (cy + 0.5) * ky - 0.5;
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
