// What the image view shows (ui/viewport.cpp): the photo as the backdrop through a camera,
// the cloth mask tinted over it and the keypoints with their skeleton. Filled by the photo
// inputs (ui/photo.cpp, through a working camera) or by an opened fit session
// (ui/session.cpp, through the session's fitted camera).
#pragma once
#include <cstdint>
#include <vector>

#include "core/geom/camera.h"
#include "core/io/image.h"
#include "core/io/keypoints.h"
#include "core/io/mask.h"

namespace pd::ui {

struct PhotoOverlays {
  Camera camera;  // the backdrop's camera in original-image pixels
  int image_width = 0, image_height = 0;
  std::vector<uint8_t> image_rgba;     // the photo (empty: none)
  std::vector<uint8_t> mask_rgba;      // the cloth mask, tinted, alpha = mask (empty: none)
  std::vector<float> keypoints_px;     // K*3: x, y, confidence (original-image pixels)
  std::vector<float> keypoints_world;  // K*3 on the camera rays at the body's depth (drawn by the overlay)
  std::vector<float> keypoint_lines_world;  // skeleton between the keypoints (2 vertices per line; photo inputs)
  int selected_keypoint = -1;               // index into keypoints_px drawn highlighted (-1: none)
  // persisted (ui_state.json "session")
  bool show_image = true, show_mask = true, show_keypoints = true;
  float mask_alpha = 0.45f;
  unsigned long version = 0;  // incremented when a session is opened or a photo loaded (everything re-uploads)
  unsigned long mask_version = 0, keypoints_version = 0;  // only the mask / the keypoints changed
};

// A fitted frame into `ov` (ui/session.cpp): the image, the cloth mask tinted green (none when
// null), the keypoints (original-image pixels; confidence 0 left out) on their camera rays at the
// camera's depth (its translation's z), so they project exactly onto their pixels, and `camera` as
// the backdrop's camera. Bumps `version` (everything re-uploads).
void set_overlay_frame(PhotoOverlays& ov, const ImageU8& image, const Mask* mask, const PersonKeypoints& keypoints,
                       const Camera& camera);

}  // namespace pd::ui
