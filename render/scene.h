// A scene = the layers of one viewport, drawn in a fixed order:
// backdrop image, body mesh, point cloud, overlay.
#pragma once
#include <glm/glm.hpp>

#include "render/layers.h"

namespace pd::render {

struct Scene {
  ImageLayer backdrop;
  MeshLayer body;
  PointLayer points;
  OverlayLayer overlay;
  glm::vec3 background{0.16f, 0.17f, 0.19f};

  // Clears and draws into the viewport (x, y, w, h) of the bound framebuffer
  // (x, y from the bottom-left, GL convention), seen through `camera`, which is
  // fitted to w x h first. In image view pass the backdrop's camera.
  void draw(const PinholeCamera& camera, int x, int y, int w, int h, bool clear = true);
  // Draws with the backdrop's own camera (the photo's view), letterboxed.
  void draw_image_view(int x, int y, int w, int h, bool clear = true);
};

}  // namespace pd::render
