// Cameras. Every view is a pinhole camera in OpenCV convention (x right, y down,
// z forward; pixel (0,0) is the centre of the top-left pixel); the GL matrices
// are derived from it, never the reverse. World frame: metres, +Y up.
// PinholeCamera is the GL view (float, glm) of the core camera pd::Camera
// (core/geom/camera.h), which owns project/unproject for the rest of the program.
#pragma once
#include <glm/glm.hpp>

#include "core/geom/camera.h"

namespace pd::render {

struct PinholeCamera {
  int width = 640, height = 480;       // image size, pixels
  float fx = 500, fy = 500;            // focal lengths, pixels
  float cx = 319.5f, cy = 239.5f;      // principal point, pixels
  glm::mat3 R{1.0f};                   // world -> camera rotation
  glm::vec3 t{0.0f};                   // world -> camera translation: X_cam = R X + t

  // The GL view of a core camera: the same numbers in float.
  static PinholeCamera from(const Camera& camera);

  glm::vec3 to_camera(const glm::vec3& world) const { return R * world + t; }
  // OpenCV pixel coordinates of a world point (undefined for points behind the camera).
  glm::vec2 project(const glm::vec3& world) const;
  glm::vec3 position() const { return -glm::transpose(R) * t; }

  // World -> OpenCV camera frame as a 4x4 ([R t; 0 1]).
  glm::mat4 view_matrix() const;
  // OpenCV camera frame -> GL clip space for a viewport of width x height pixels,
  // depth range [near, far] metres mapped to NDC [-1, 1].
  glm::mat4 projection_matrix(float near_m, float far_m) const;

  // The same view shown in a viewport of another size: the image is scaled to
  // fit and centred (letterboxed). `image_rect` gets the image's pixel-edge
  // rectangle in the viewport (x0, y0, x1, y1), y down.
  PinholeCamera fit_to_viewport(int viewport_w, int viewport_h, glm::vec4* image_rect = nullptr) const;
};

// Orbit camera around a target; produces a PinholeCamera for a given viewport.
// yaw = 0, pitch = 0 looks at the body's front (camera on +Z, looking along -Z).
struct OrbitCamera {
  glm::vec3 target{0.0f, 0.0f, 0.0f};
  float yaw_deg = 0.0f;     // about +Y; positive moves the camera towards +X
  float pitch_deg = 0.0f;   // positive looks from above
  float distance = 3.0f;    // metres from target
  float fov_y_deg = 35.0f;  // vertical field of view

  PinholeCamera pinhole(int width, int height) const;
  void orbit(float dx_px, float dy_px);                      // mouse drag
  void pan(float dx_px, float dy_px, int viewport_height);   // mouse drag, keeps the point under the cursor
  void zoom(float wheel_steps);                              // > 0 moves closer
  // Places target and distance so that the box [lo, hi] fills the view (margin > 1 leaves space).
  void frame(const glm::vec3& lo, const glm::vec3& hi, float aspect, float margin = 1.1f);
};

}  // namespace pd::render
