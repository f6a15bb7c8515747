#include "render/scene.h"

namespace pd::render {

void Scene::draw(const PinholeCamera& camera, int x, int y, int w, int h, bool clear) {
  if (w <= 0 || h <= 0) return;
  glViewport(x, y, w, h);
  glEnable(GL_SCISSOR_TEST);
  glScissor(x, y, w, h);
  if (clear) {
    glClearColor(background.r, background.g, background.b, 1.0f);
    glClearDepth(1.0);
    glDepthMask(GL_TRUE);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  }
  glm::vec4 rect{0, 0, static_cast<float>(w), static_cast<float>(h)};
  const PinholeCamera fitted = camera.width == w && camera.height == h ? camera : camera.fit_to_viewport(w, h, &rect);
  if (!backdrop.empty() && backdrop.visible) {
    glm::vec4 image_rect;
    backdrop.camera.fit_to_viewport(w, h, &image_rect);
    backdrop.draw(image_rect, w, h);
    if (!mask.empty() && mask.visible) mask.draw(image_rect, w, h);
  }
  const DrawContext dc = DrawContext::from_camera(fitted);
  body.draw(dc);
  garment.draw(dc);
  points.draw(dc);
  outfit.draw(dc);
  garment_points.draw(dc);
  overlay.draw(dc);
  keypoints.draw(dc);
  glDisable(GL_SCISSOR_TEST);
}

void Scene::draw_image_view(int x, int y, int w, int h, bool clear) { draw(backdrop.camera, x, y, w, h, clear); }

}  // namespace pd::render
