// A scene = the layers of one viewport, drawn in a fixed order:
// backdrop image, mask image, body mesh, garment mesh, body points, outfit points,
// garment sample points, skeleton overlay, keypoint overlay.
#pragma once
#include <glm/glm.hpp>

#include "render/layers.h"

namespace pd::render {

struct Scene {
  ImageLayer backdrop;
  ImageLayer mask;          // drawn over the backdrop in the same rectangle (its camera is the backdrop's)
  MeshLayer body;
  MeshLayer garment;        // a garment mesh (dataset sample)
  PointLayer points;        // the body's drape points
  PointLayer outfit;        // the draped outfit
  PointLayer garment_points;  // a dataset sample's points
  OverlayLayer overlay;     // skeleton
  OverlayLayer keypoints;   // 2D keypoints (placed on their camera rays)
  glm::vec3 background{0.16f, 0.17f, 0.19f};

  // Clears and draws into the viewport (x, y, w, h) of the bound framebuffer
  // (x, y from the bottom-left, GL convention), seen through `camera`, which is
  // fitted to w x h first. In image view pass the backdrop's camera.
  void draw(const PinholeCamera& camera, int x, int y, int w, int h, bool clear = true);
  // Draws with the backdrop's own camera (the photo's view), letterboxed.
  void draw_image_view(int x, int y, int w, int h, bool clear = true);
};

}  // namespace pd::render
