// Cameras. The program has one camera type, pd::Camera (core/geom/camera.h): a
// pinhole camera in OpenCV convention (x right, y down, z forward; pixel (0,0) is
// the centre of the top-left pixel; X_cam = R X_world + t), which owns project /
// unproject. World frame: metres, +Y up. This header derives the GL side from it
// (float, glm), never the reverse: the view and projection matrices, the camera
// fitted to a viewport, and the orbit camera of the 3D view, which produces a
// pd::Camera for a given viewport.
#pragma once
#include <glm/glm.hpp>

#include "core/geom/camera.h"

namespace pd::render {

// The camera's world -> camera rotation R and translation t in float (glm: [column][row]).
glm::mat3 rotation_matrix(const Camera& c);
glm::vec3 translation(const Camera& c);
// Sets R (world -> camera) and t (metres) from float values (exact: float -> double).
void set_pose(Camera& c, const glm::mat3& R, const glm::vec3& t);

// OpenCV pixel coordinates (u, v) of a world point: Camera::project in float
// (undefined for points behind the camera).
glm::vec2 project(const Camera& c, const glm::vec3& world);
// The camera centre in world coordinates, metres: -R^T t.
glm::vec3 camera_position(const Camera& c);

// World -> OpenCV camera frame as a 4x4 ([R t; 0 1]).
glm::mat4 view_matrix(const Camera& c);
// OpenCV camera frame -> GL clip space for a viewport of c.width x c.height pixels,
// depth range [near, far] metres mapped to NDC [-1, 1].
glm::mat4 projection_matrix(const Camera& c, float near_m, float far_m);

// The same view shown in a viewport of another size: the image is scaled to
// fit and centred (letterboxed). `image_rect` gets the image's pixel-edge
// rectangle in the viewport (x0, y0, x1, y1), y down. Computed in float.
Camera fit_to_viewport(const Camera& c, int viewport_w, int viewport_h, glm::vec4* image_rect = nullptr);

// Orbit camera around a target; produces a pd::Camera for a given viewport.
// yaw = 0, pitch = 0 looks at the body's front (camera on +Z, looking along -Z).
struct OrbitCamera {
  glm::vec3 target{0.0f, 0.0f, 0.0f};
  float yaw_deg = 0.0f;     // about +Y; positive moves the camera towards +X
  float pitch_deg = 0.0f;   // positive looks from above
  float distance = 3.0f;    // metres from target
  float fov_y_deg = 35.0f;  // vertical field of view

  // The view for a width x height viewport (computed in float; principal point at the centre).
  Camera pinhole(int width, int height) const;
  void orbit(float dx_px, float dy_px);                      // mouse drag
  void pan(float dx_px, float dy_px, int viewport_height);   // mouse drag, keeps the point under the cursor
  void zoom(float wheel_steps);                              // > 0 moves closer
  // Places target and distance so that the box [lo, hi] fills the view (margin > 1 leaves space).
  void frame(const glm::vec3& lo, const glm::vec3& hi, float aspect, float margin = 1.1f);
};

}  // namespace pd::render
