// A scene = the layers of one viewport, drawn in a fixed order:
// backdrop image, mask image, body mesh, garment mesh, body points, outfit points,
// garment sample points, neural image, skeleton overlay, keypoint overlay. Every view is a
// pd::Camera (the program's one camera type, render/camera.h derives the GL matrices).
#pragma once
#include <glm/glm.hpp>

#include <cstdint>
#include <memory>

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
  ImageLayer neural;        // the neural render (RGBA) through its camera, over the 3D layers (ui/neural_view.h)
  OverlayLayer overlay;     // skeleton
  OverlayLayer keypoints;   // 2D keypoints (placed on their camera rays)
  glm::vec3 background{0.16f, 0.17f, 0.19f};

  // Clears and draws into the viewport (x, y, w, h) of the bound framebuffer
  // (x, y from the bottom-left, GL convention), seen through `camera` (pixels of
  // its own width x height), which is fitted to w x h first. In image view pass the backdrop's camera.
  void draw(const Camera& camera, int x, int y, int w, int h, bool clear = true);
  // Draws with the backdrop's own camera (the photo's view), letterboxed.
  void draw_image_view(int x, int y, int w, int h, bool clear = true);

  // A hash of everything draw() depends on: the layers' contents (content_version) and
  // public fields, the background, the camera and the viewport size. Equal keys draw
  // equal pixels.
  uint64_t key(const Camera& camera, int w, int h) const;
};

// The last frame of a scene, kept in an offscreen target: draw() re-renders only when
// the scene's key changed and otherwise copies the kept pixels (a fit updates the
// outfit ~10 times a second while the window redraws 40-60 times; on a software
// rasteriser the copy costs a fraction of the render, and the CPU goes to the fit).
class FrameCache {
 public:
  FrameCache();
  ~FrameCache();
  // Draws `scene` through `camera` into the viewport (x, y, w, h) of the default
  // framebuffer (GL convention, from the bottom-left), cleared to its background.
  void draw(Scene& scene, const Camera& camera, int x, int y, int w, int h);
  void invalidate() { valid_ = false; }
  // True when draw() with these arguments would only copy the kept pixels.
  bool current(const Scene& scene, const Camera& camera, int w, int h) const;
  long rendered() const { return rendered_; }  // frames drawn from the scene
  long reused() const { return reused_; }      // frames copied from the kept pixels
  bool enabled = true;                         // off: every frame is rendered (for tests)

 private:
  struct Target;
  std::unique_ptr<Target> target_;
  uint64_t key_ = 0;
  bool valid_ = false;
  long rendered_ = 0, reused_ = 0;
};

}  // namespace pd::render
