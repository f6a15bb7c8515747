#include "render/scene.h"

#include "core/util/hash.h"
#include "render/framebuffer.h"

namespace pd::render {

void Scene::draw(const Camera& camera, int x, int y, int w, int h, bool clear) {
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
  const Camera fitted = camera.width == w && camera.height == h ? camera : fit_to_viewport(camera, w, h, &rect);
  if (!backdrop.empty() && backdrop.visible) {
    glm::vec4 image_rect;
    fit_to_viewport(backdrop.camera, w, h, &image_rect);
    backdrop.draw(image_rect, w, h);
    if (!mask.empty() && mask.visible) mask.draw(image_rect, w, h);
  }
  const DrawContext dc = DrawContext::from_camera(fitted);
  body.draw(dc);
  garment.draw(dc);
  points.draw(dc);
  outfit.draw(dc);
  garment_points.draw(dc);
  if (!neural.empty() && neural.visible) {
    glm::vec4 image_rect;
    fit_to_viewport(neural.camera, w, h, &image_rect);
    neural.draw(image_rect, w, h);
  }
  overlay.draw(dc);
  keypoints.draw(dc);
  glDisable(GL_SCISSOR_TEST);
}

void Scene::draw_image_view(int x, int y, int w, int h, bool clear) { draw(backdrop.camera, x, y, w, h, clear); }

namespace {

Hasher64& add_camera(Hasher64& k, const Camera& c) {
  return k.add(c.width).add(c.height).add(c.fx).add(c.fy).add(c.cx).add(c.cy).add(c.R).add(c.t);
}

}  // namespace

uint64_t Scene::key(const Camera& camera, int w, int h) const {
  Hasher64 k;
  add_camera(k, camera).add(w).add(h).add(background);
  for (const ImageLayer* l : {&backdrop, &mask, &neural}) add_camera(k.add(l->content_version()).add(l->visible).add(l->opacity), l->camera);
  for (const MeshLayer* l : {&body, &garment})
    k.add(l->content_version()).add(l->visible).add(l->color_by_part).add(l->cull_back_faces).add(l->color);
  for (const PointLayer* l : {&points, &outfit, &garment_points})
    k.add(l->content_version()).add(l->visible).add(l->size_px).add(l->shaded).add(l->lift_m).add(l->coloring).add(l->color);
  for (const OverlayLayer* l : {&overlay, &keypoints})
    k.add(l->content_version()).add(l->visible).add(l->on_top).add(l->point_size_px).add(l->line_width_px);
  return k.h;
}

struct FrameCache::Target {
  std::unique_ptr<Framebuffer> fb;
};

FrameCache::FrameCache() : target_(std::make_unique<Target>()) {}
FrameCache::~FrameCache() = default;

bool FrameCache::current(const Scene& s, const Camera& camera, int w, int h) const {
  if (!enabled || !valid_ || !target_->fb || target_->fb->width() != w || target_->fb->height() != h) return false;
  return s.key(camera, w, h) == key_;
}

void FrameCache::draw(Scene& s, const Camera& camera, int x, int y, int w, int h) {
  if (w <= 0 || h <= 0) return;
  if (!enabled) {
    s.draw(camera, x, y, w, h, true);
    ++rendered_;
    return;
  }
  const uint64_t k = s.key(camera, w, h);
  if (!target_->fb || target_->fb->width() != w || target_->fb->height() != h) {
    target_->fb = std::make_unique<Framebuffer>(w, h, 1);
    valid_ = false;
  }
  if (!valid_ || k != key_) {
    target_->fb->bind();
    s.draw(camera, 0, 0, w, h, true);
    key_ = k;
    valid_ = true;
    ++rendered_;
  } else {
    ++reused_;
  }
  target_->fb->blit_to_default(x, y);
}

}  // namespace pd::render
