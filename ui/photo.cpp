// The Input step's photo (no ImGui): an image, an image folder entry or a video frame, shown
// at once as the image-view backdrop through a working camera; the mask and keypoints overlays
// (ui/mask_edit.cpp, ui/keypoints_edit.cpp edit them) are pushed into s.overlays from here.
#include "ui/photo.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "core/io/image.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "ui/app_state.h"
#include "ui/ui_state_file.h"

namespace pd::ui {
namespace {

// The working camera of a photo before any fit: a front view (pi about X) at 5000 px per
// 512 px of image height, the body (1.9 m tall around y = -0.1) filling the height.
Camera photo_camera(int w, int h) {
  Camera c = Camera::front_view(w, h, 5000.0 * h / 512.0);
  c.cx = 0.5 * (w - 1);
  c.cy = 0.5 * (h - 1);
  c.t = {0.0, -0.1, c.fy * 1.9 / h};
  return c;
}

std::string size_str(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

// The world point of pixel (u, v) at the body's depth (the camera translation's z).
glm::vec3 on_ray(const Camera& c, float u, float v) {
  const auto w = c.unproject(u, v, std::max(0.1, c.t[2]));
  return glm::vec3(float(w[0]), float(w[1]), float(w[2]));
}

}  // namespace

// The mask as the tinted overlay the viewport draws.
void show_mask(AppState& s) {
  PhotoOverlays& v = s.overlays;
  const MaskImage& m = s.mask_edit.mask;
  v.mask_rgba.assign(m.data.size() * 4, 0);
  for (size_t i = 0; i < m.data.size(); ++i) {
    uint8_t* q = &v.mask_rgba[i * 4];
    q[0] = 40, q[1] = 220, q[2] = 90, q[3] = m.data[i] ? 255 : 0;
  }
  ++v.mask_version;
}

// The current person's keypoints (and skeleton) on their camera rays.
void show_keypoints(AppState& s) {
  PhotoOverlays& v = s.overlays;
  v.keypoints_px.clear();
  v.keypoints_world.clear();
  v.keypoint_lines_world.clear();
  v.selected_keypoint = -1;
  const PersonKeypoints* p = current_person(s);
  if (p) {
    std::vector<int> shown(kBody25Count, -1);
    for (int k = 0; k < kBody25Count; ++k) {
      const Keypoint& kp = p->points[k];
      if (kp.confidence <= 0) continue;
      shown[k] = static_cast<int>(v.keypoints_px.size() / 3);
      if (k == s.keypoints_edit.selected) v.selected_keypoint = shown[k];
      v.keypoints_px.insert(v.keypoints_px.end(), {kp.x, kp.y, kp.confidence});
      const glm::vec3 w = on_ray(v.camera, kp.x, kp.y);
      v.keypoints_world.insert(v.keypoints_world.end(), {w.x, w.y, w.z});
    }
    for (const auto& e : body25_edges()) {
      if (shown[e[0]] < 0 || shown[e[1]] < 0) continue;
      for (int k : e) {
        const glm::vec3 w = on_ray(v.camera, p->points[k].x, p->points[k].y);
        v.keypoint_lines_world.insert(v.keypoint_lines_world.end(), {w.x, w.y, w.z});
      }
    }
  }
  ++v.keypoints_version;
}

bool is_photo_step(Step step) {
  return step == Step::Input || step == Step::Mask || step == Step::Keypoints;
}

bool load_photo(AppState& s, const std::string& path, int frame) {
  namespace fs = std::filesystem;
  PhotoInputs& p = s.photo;
  p.attempted = true;
  try {
    if (path.empty()) throw_error("photo", "no file given: an image, an image folder or a video");
    if (!fs::exists(path)) throw_error(path, "file not found (expected an image, an image folder or a video)");
    std::vector<std::string> folder;
    std::string file = path;
    int count = 1;
    ImageU8 img;
    const bool video = !fs::is_directory(path) && is_video_file(path);
    if (fs::is_directory(path)) {
      folder = list_image_folder(path);
      if (folder.empty()) throw_error(path, "image folder without images (png, jpg, jpeg, bmp, tif, tiff, webp)");
      count = static_cast<int>(folder.size());
      frame = std::clamp(frame, 0, count - 1);
      file = folder[frame];
      img = load_image(file);
    } else if (video) {
      count = video_frame_count(path);
      if (count <= 0) throw_error(path, "video without frames");
      frame = std::clamp(frame, 0, count - 1);
      img = read_video_frame(path, frame);
    } else {
      frame = 0;
      img = load_image(path);
    }
    const bool same_size = img.width == p.width && img.height == p.height;
    p.source = path;
    p.image_file = file;
    p.folder = std::move(folder);
    p.is_video = video;
    p.frame = frame;
    p.frame_count = count;
    p.width = img.width;
    p.height = img.height;
    p.rgb = std::move(img.data);
    p.error.clear();
    MaskEdit& me = s.mask_edit;
    if (!same_size && !me.mask.empty()) {
      log_warning("mask ", size_str(me.mask.width, me.mask.height), " dropped: the photo is ", size_str(p.width, p.height));
      me.mask = {};
      me.mask_undo.clear();
      me.mask_source.clear();
    }
    // Show it now, through the working camera (a fitted session of another photo is closed).
    PhotoOverlays v;
    v.camera = photo_camera(p.width, p.height);
    v.image_width = p.width;
    v.image_height = p.height;
    v.image_rgba.assign(size_t(p.width) * p.height * 4, 255);
    for (size_t i = 0; i < size_t(p.width) * p.height; ++i)
      for (int c = 0; c < 3; ++c) v.image_rgba[i * 4 + c] = p.rgb[i * 3 + c];
    v.show_image = s.overlays.show_image;
    v.show_mask = s.overlays.show_mask;
    v.show_keypoints = s.overlays.show_keypoints;
    v.mask_alpha = s.overlays.mask_alpha;
    v.version = s.overlays.version + 1;
    v.mask_version = s.overlays.mask_version;
    v.keypoints_version = s.overlays.keypoints_version;
    s.overlays = std::move(v);
    s.session = SessionView{};  // a fitted session of another photo is closed
    p.shown_session = s.overlays.version;
    show_mask(s);
    show_keypoints(s);
    s.view.image_view = true;
    s.steps[Step::Input] = StepState::Done;
    log_info("photo ", file, video ? " frame " + std::to_string(frame) : std::string(), ": ", size_str(p.width, p.height));
    return true;
  } catch (const std::exception& e) {
    p.error = e.what();
    log_warning(p.error);
    return false;
  }
}

bool set_photo_frame(AppState& s, int frame) {
  if (s.photo.source.empty()) return false;
  return load_photo(s, s.photo.source, frame);
}

void load_photo_inputs(AppState& s) {
  const FitRun& f = s.fit;
  const std::string image = f.image.empty() ? asset_path("samples/sample.png") : f.image;
  const std::string mask = f.mask.empty() ? asset_path("samples/sample_mask.png") : f.mask;
  const std::string kps = f.keypoints.empty() ? asset_path("samples/sample_keypoints.json") : f.keypoints;
  if (!load_photo(s, image)) return;
  if (std::filesystem::exists(mask)) import_mask(s, mask);
  if (std::filesystem::exists(kps)) import_keypoints(s, kps);
  restore_recovered_edits(s);  // a killed app's unsaved edits of this photo
}

void update_photo(AppState& s) {
  PhotoInputs& p = s.photo;
  if (!p.attempted && s.session.dir.empty() && is_photo_step(s.current_step)) load_photo_inputs(s);
  // The fit's session opened (same photo, its fitted camera): the edited overlays on its rays.
  if (p.shown_session != s.overlays.version && !s.session.dir.empty() && s.session.dir == s.fit.last_out_dir &&
      s.overlays.image_width == p.width && s.overlays.image_height == p.height) {
    p.shown_session = s.overlays.version;
    if (!s.mask_edit.mask.empty()) show_mask(s);
    if (!s.keypoints_edit.people.empty()) show_keypoints(s);
  }
  update_grabcut(s);
}

}  // namespace pd::ui
