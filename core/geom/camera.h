// Pinhole camera, OpenCV convention: camera x right, y down, z forward;
// extrinsics R, t map world (body frame: metres, +Y up, body faces +Z) to camera:
// X_cam = R * X_world + t; u = fx * x/z + cx, v = fy * y/z + cy (pixels of the image
// the camera belongs to, pixel centres at integers). Torch-free: core/fit, render/
// (which builds its GL view from it) and ui/ share this one camera type.
#pragma once
#include <array>
#include <string>

#include <nlohmann/json_fwd.hpp>

namespace pd {

struct Camera {
  int width = 0, height = 0;   // image size in pixels
  double fx = 5000, fy = 5000, cx = 0, cy = 0;
  std::array<double, 9> R{1, 0, 0, 0, 1, 0, 0, 0, 1};  // row-major world -> camera
  std::array<double, 3> t{0, 0, 0};                     // metres

  // FACTS default: focal 5000 px, principal point at the image centre, and the
  // camera looking at the body's front: R = rotation by pi about X (world +Y up ->
  // image up, world +Z -> towards the camera), t = (0, 0, depth).
  static Camera front_view(int width, int height, double focal = 5000.0, double depth = 20.0);
  // A camera at world point `eye` looking at `target` (principal point at the image
  // centre, focal in pixels), its image rows pointing down the world -Y direction as far
  // as the view allows (camera x = forward x world +Y, normalised). `eye - target` must
  // not be parallel to +Y.
  static Camera look_at(int width, int height, double focal, const std::array<double, 3>& eye,
                        const std::array<double, 3>& target);
  // A camera on an orbit around `target` (world): at the body's front turned by `yaw_deg` about
  // world +Y (90: seen from its left, +X) and raised by `elevation_deg`, looking at the target
  // with world +Y up in the image, at the distance where `extent_m` metres span `fill` of the
  // image height. Principal point at the image centre.
  static Camera orbit_view(int width, int height, const std::array<double, 3>& target, double extent_m,
                           double yaw_deg, double elevation_deg = 0.0, double fill = 0.85, double focal = 5000.0);

  std::array<double, 3> to_camera(const std::array<double, 3>& X) const;
  // Projects a world point: {u, v, z_cam}.
  std::array<double, 3> project(const std::array<double, 3>& X) const;
  // Inverse of project: the world point on the ray through pixel (u, v) at camera depth
  // z_cam (metres), X = R^T ((u - cx) / fx * z_cam, (v - cy) / fy * z_cam, z_cam) - t).
  std::array<double, 3> unproject(double u, double v, double z_cam) const;
  // Same camera for an image resized by `scale` and shifted by (dx, dy): u' = scale*u + dx.
  Camera transformed(double scale, double dx, double dy, int new_width, int new_height) const;
  // Same camera for the whole image resampled to new_width x new_height (each axis scaled on
  // its own, pixel centres kept: u' = (u + 0.5) * new_width / width - 0.5).
  Camera resized(int new_width, int new_height) const;
};

nlohmann::json camera_to_json(const Camera& c);
Camera camera_from_json(const nlohmann::json& j, const std::string& where);  // pd::Error naming the field

}  // namespace pd
