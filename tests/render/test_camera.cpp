// Camera math: the GL matrices derived from the OpenCV pinhole camera put a
// world point exactly where pd::Camera::project says; orbit conventions.
#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

#include "render/camera.h"

using pd::render::OrbitCamera;
using pd::Camera;
using pd::render::camera_position;
using pd::render::fit_to_viewport;
using pd::render::project;

namespace {

// Window-pixel position (OpenCV convention: centres at integers, y down) of a
// world point pushed through the GL matrices of a camera.
glm::vec2 gl_pixel(const Camera& c, const glm::vec3& X) {
  glm::vec4 clip = pd::render::projection_matrix(c, 0.1f, 50.0f) * pd::render::view_matrix(c) * glm::vec4(X, 1.0f);
  glm::vec3 ndc = glm::vec3(clip) / clip.w;
  return {(ndc.x + 1.0f) * 0.5f * c.width - 0.5f, (1.0f - ndc.y) * 0.5f * c.height - 0.5f};
}

Camera rotated_camera() {
  Camera c;
  c.width = 320;
  c.height = 240;
  c.fx = 400;
  c.fy = 380;
  c.cx = 150.5f;
  c.cy = 130.0f;
  pd::render::set_pose(c, glm::mat3(glm::rotate(glm::mat4(1.0f), 0.3f, glm::normalize(glm::vec3(0.2f, 1.0f, 0.1f)))),
                       {0.1f, -0.2f, 4.0f});
  return c;
}

}  // namespace

TEST(Camera, GlProjectionMatchesPinholeProjection) {
  const Camera c = rotated_camera();
  for (glm::vec3 X : {glm::vec3(0, 0, 0), glm::vec3(0.4f, -0.3f, 0.2f), glm::vec3(-0.7f, 0.5f, -0.6f)}) {
    const glm::vec2 expected = project(c, X);
    const glm::vec2 got = gl_pixel(c, X);
    EXPECT_NEAR(got.x, expected.x, 1e-3f);
    EXPECT_NEAR(got.y, expected.y, 1e-3f);
  }
  // Depth: the near plane maps to NDC -1 and the far plane to +1.
  Camera id;  // 640x480, focal 500, principal point at the centre
  id.width = 640;
  id.height = 480;
  id.fx = id.fy = 500;
  id.cx = 319.5;
  id.cy = 239.5;
  glm::mat4 P = pd::render::projection_matrix(id, 0.5f, 10.0f);
  glm::vec4 n = P * glm::vec4(0, 0, 0.5f, 1), f = P * glm::vec4(0, 0, 10.0f, 1);
  EXPECT_NEAR(n.z / n.w, -1.0f, 1e-5f);
  EXPECT_NEAR(f.z / f.w, 1.0f, 1e-5f);
}

TEST(Camera, FitToViewportScalesAndCentresTheImage) {
  const Camera c = rotated_camera();  // 320x240 into 800x400: scale 400/240, pillarboxed
  glm::vec4 rect;
  const Camera v = fit_to_viewport(c, 800, 400, &rect);
  const float s = 400.0f / 240.0f;
  EXPECT_NEAR(rect.w - rect.y, 400.0f, 1e-3f);
  EXPECT_NEAR(rect.z - rect.x, 320.0f * s, 1e-3f);
  EXPECT_NEAR(rect.x, 0.5f * (800.0f - 320.0f * s), 1e-3f);
  const glm::vec3 X(0.3f, 0.2f, -0.1f);
  const glm::vec2 p = project(c, X), q = project(v, X);
  // Pixel-edge coordinates scale by s and shift by the rectangle's corner.
  EXPECT_NEAR(q.x + 0.5f, rect.x + s * (p.x + 0.5f), 1e-3f);
  EXPECT_NEAR(q.y + 0.5f, rect.y + s * (p.y + 0.5f), 1e-3f);
}

TEST(Camera, OrbitFrontViewShowsTheBodysLeftOnTheImageRight) {
  OrbitCamera o;
  o.target = {0, 0, 0};
  o.distance = 3.0f;
  const Camera c = o.pinhole(400, 300);
  EXPECT_NEAR(camera_position(c).z, 3.0f, 1e-4f);                       // in front of the body (+Z)
  EXPECT_GT(project(c, {0.5f, 0, 0}).x, project(c, {0, 0, 0}).x);   // body's left (+X) -> image right
  EXPECT_LT(project(c, {0, 0.5f, 0}).y, project(c, {0, 0, 0}).y);   // up (+Y) -> image top
  EXPECT_NEAR(project(c, {0, 0, 0}).x, c.cx, 1e-3f);
  // Yaw 90: the camera moves to the body's left side.
  o.yaw_deg = 90.0f;
  EXPECT_NEAR(camera_position(o.pinhole(400, 300)).x, 3.0f, 1e-3f);
}

TEST(Camera, PanMovesTargetAndZoomChangesDistance) {
  OrbitCamera o;
  const float d0 = o.distance;
  o.zoom(2.0f);
  EXPECT_LT(o.distance, d0);
  o.zoom(-2.0f);
  EXPECT_NEAR(o.distance, d0, 1e-4f);
  const Camera before = o.pinhole(400, 300);
  const glm::vec2 p0 = project(before, {0, 0, 0});
  o.pan(40.0f, 0.0f, 300);  // drag right: the scene follows the cursor
  const glm::vec2 p1 = project(o.pinhole(400, 300), {0, 0, 0});
  EXPECT_NEAR(p1.x - p0.x, 40.0f, 0.5f);
  EXPECT_NEAR(p1.y, p0.y, 1e-3f);
}

TEST(Camera, FrameFitsTheBoxInView) {
  OrbitCamera o;
  o.frame({-0.9f, -1.0f, -0.2f}, {0.9f, 0.7f, 0.2f}, 1.0f, 1.0f);
  const Camera c = o.pinhole(500, 500);
  for (float x : {-0.9f, 0.9f})
    for (float y : {-1.0f, 0.7f}) {
      const glm::vec2 p = project(c, {x, y, 0.0f});
      EXPECT_GE(p.x, -0.5f);
      EXPECT_LE(p.x, 499.5f);
      EXPECT_GE(p.y, -0.5f);
      EXPECT_LE(p.y, 499.5f);
    }
}
