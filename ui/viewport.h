// The centre viewport: turns AppState into a render::Scene, handles orbit/pan/
// zoom input and draws the scene into its rectangle of the window.
#pragma once
#include "render/image.h"
#include "render/scene.h"
#include "ui/app_state.h"

namespace pd::ui {

struct Rect {
  float x = 0, y = 0, w = 0, h = 0;  // window coordinates (ImGui's), y down
  bool contains(float px, float py) const { return px >= x && py >= y && px < x + w && py < y + h; }
};

class Viewport {
 public:
  // Brings the scene up to date with the state (uploads happen at draw time, only what changed).
  void sync(AppState& s, const Rect& r);
  // Mouse: left drag orbit, right/middle (or Shift+left) drag pan, wheel zoom. Only when ImGui does not want the mouse.
  void handle_input(AppState& s, const Rect& r);
  // Draws into the bound framebuffer (the frame's target: the window's, or headless an offscreen one; with
  // the frame cache on it must be framebuffer 0); `scale` = framebuffer pixels per window unit, fb_height in pixels.
  void draw(AppState& s, const Rect& r, float scale_x, float scale_y, int fb_height);
  // True when draw() with these arguments would put the same pixels at the same place as the
  // last draw() (the kept frame is current, nothing to save or render offscreen).
  bool unchanged(const AppState& s, const Rect& r, float scale_x, float scale_y, int fb_height) const;
  // Renders the current view offscreen at width x height (MSAA) - the Render step's "Render PNG".
  render::RgbaImage render_offscreen(AppState& s, int width, int height, int samples = 4);
  render::Scene& scene() { return scene_; }
  // The kept last frame: the scene is re-rendered only when its key changes (tests switch it off).
  render::FrameCache& frame_cache() { return frame_cache_; }
  // True when the view looks through the session camera (a session photo is open and
  // View > "Image view" is on); orbit/pan/zoom are off then.
  static bool image_view(const AppState& s);
  // Window coordinates -> image pixels of the backdrop's camera letterboxed into `r` (pixel
  // centres at integers), and back.
  static glm::vec2 window_to_image(const Camera& c, const Rect& r, float wx, float wy);
  static glm::vec2 image_to_window(const Camera& c, const Rect& r, float u, float v);

 private:
  render::Scene scene_;
  render::FrameCache frame_cache_;
  render::Scene render_scene_;  // the Render step's frames (ui/render_run.h), drawn offscreen like scene_
  const Body* render_body_ = nullptr;
  unsigned long neural_version_ = ~0ul;
  // Draws the frame the Render step's job waits for (if any) and hands its pixels back.
  void serve_render_frame(AppState& s);
  const Body* body_ = nullptr;
  unsigned long pose_version_ = ~0ul;
  unsigned long outfit_version_ = ~0ul, dataset_version_ = ~0ul, session_version_ = ~0ul;
  unsigned long mask_version_ = ~0ul, keypoints_version_ = ~0ul;
  int drawn_x_ = -1, drawn_y_ = -1, drawn_w_ = -1, drawn_h_ = -1;  // where the last draw() put the view
  // Image view in the Mask / Keypoints step: the mouse edits the mask / keypoints (image pixels).
  void handle_photo_input(AppState& s, const Rect& r);
  Camera view_camera(const AppState& s, int w, int h) const;
  bool dragging_ = false;
};

}  // namespace pd::ui
