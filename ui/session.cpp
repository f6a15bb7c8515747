// Fit session logic (no ImGui): a session folder written by `pointdrape fit`
// (core/fit/fit_session.h) -> photo backdrop through the session camera, cloth-mask
// overlay, keypoints, the fitted body and the fitted outfit (re-draped live from its code).
#include "ui/session.h"

#include <filesystem>

#include "core/fit/fit_session.h"
#include "core/util/error.h"
#include "ui/app_state.h"
#include "ui/video_timeline.h"

namespace pd::ui {
namespace {

std::vector<uint8_t> to_rgba(const ImageU8& img) {  // any channel count -> RGBA, opaque
  std::vector<uint8_t> out(size_t(img.width) * img.height * 4, 255);
  for (size_t i = 0; i < size_t(img.width) * img.height; ++i)
    for (int c = 0; c < 3; ++c) out[i * 4 + c] = img.data[i * img.channels + (img.channels >= 3 ? c : 0)];
  return out;
}

}  // namespace

void set_overlay_frame(PhotoOverlays& ov, const ImageU8& image, const Mask* mask, const PersonKeypoints& keypoints,
                       const Camera& camera) {
  ov.camera = camera;
  ov.image_width = image.width;
  ov.image_height = image.height;
  ov.image_rgba = to_rgba(image);
  ov.mask_rgba.clear();
  if (mask && mask->width == image.width && mask->height == image.height) {
    ov.mask_rgba.assign(mask->data.size() * 4, 0);
    for (size_t i = 0; i < mask->data.size(); ++i) {
      uint8_t* p = &ov.mask_rgba[i * 4];
      p[0] = 40, p[1] = 220, p[2] = 90, p[3] = mask->data[i] ? 255 : 0;
    }
  }
  ov.keypoints_px.clear();
  ov.keypoints_world.clear();
  ov.keypoint_lines_world.clear();
  const double depth = std::max(0.1, camera.t[2]);
  for (const Keypoint& k : keypoints.points) {
    if (k.confidence <= 0) continue;
    ov.keypoints_px.insert(ov.keypoints_px.end(), {k.x, k.y, k.confidence});
    const auto w = camera.unproject(k.x, k.y, depth);
    ov.keypoints_world.insert(ov.keypoints_world.end(), {float(w[0]), float(w[1]), float(w[2])});
  }
  ++ov.version;
}

void open_session(AppState& s, const std::string& dir) {
  namespace fs = std::filesystem;
  if (!fs::is_directory(dir)) throw_error(dir, "not a fit session folder (it does not exist)");
  if (!fs::exists(dir + "/session.json"))
    throw_error(dir + "/session.json", "missing: a fit session folder is written by `pointdrape fit --out DIR`");
  const FitSession fs_ = load_session(dir);  // pd::Error naming file and field
  SessionView v;
  PhotoOverlays ov;  // what the image view shows of it
  v.dir = dir;
  ov.camera = fs_.camera_original;
  ov.image_width = fs_.image_width;
  ov.image_height = fs_.image_height;
  if (ov.image_width <= 0 || ov.image_height <= 0 || fs_.camera_original.width != ov.image_width ||
      fs_.camera_original.height != ov.image_height)
    throw_error(dir + "/session.json", "field 'image_size' (" + std::to_string(ov.image_width) + "x" +
                                           std::to_string(ov.image_height) + ") does not match camera_original (" +
                                           std::to_string(fs_.camera_original.width) + "x" +
                                           std::to_string(fs_.camera_original.height) + ")");
  // The photo (the inputs are referenced by absolute path), the cloth mask (a missing mask file is
  // only a warning) and the keypoints (stored in crop pixels).
  const std::string& image_path = fs_.inputs.image;
  const ImageU8 image = is_video_file(image_path) ? read_video_frame(image_path, fs_.inputs.frame) : load_image(image_path);
  if (image.width != ov.image_width || image.height != ov.image_height)
    throw_error(image_path, "image is " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                                ", the session expects " + std::to_string(ov.image_width) + "x" +
                                std::to_string(ov.image_height));
  Mask mask;
  const std::string& mask_path = fs_.inputs.mask;
  if (!mask_path.empty()) {
    try {
      mask = load_cloth_mask(mask_path, fs_.inputs.mask_options, ov.image_width, ov.image_height);
    } catch (const std::exception& e) {
      log_warning("session mask not shown: ", e.what());
    }
  }
  PersonKeypoints kp = fs_.keypoints_crop;
  for (Keypoint& k : kp.points) {
    const auto uv = fs_.crop.to_original(k.x, k.y);
    k.x = float(uv[0]);
    k.y = float(uv[1]);
  }
  set_overlay_frame(ov, image, mask.data.empty() ? nullptr : &mask, kp, fs_.camera_original);
  v.fitted_points = fs_.points;
  v.code = fs_.code;
  v.body = fs_.body;
  v.body_path = fs_.body_path;
  v.model_source = fs_.model_source;
  v.mask_iou = fs_.mask_iou;
  v.reproj_px = fs_.reproj_px;
  ov.show_image = s.overlays.show_image;
  ov.show_mask = s.overlays.show_mask;
  ov.show_keypoints = s.overlays.show_keypoints;
  ov.mask_alpha = s.overlays.mask_alpha;
  ov.version = s.overlays.version + 1;

  // Everything read: apply (a failure above leaves the state as it was).
  const bool other_body = !v.body_path.empty() && v.body_path != s.loaded_body_path &&
                          !(s.body_job.running() && v.body_path == s.body_path);
  if (other_body) {
    if (s.body_job.running()) throw_error("session", "a body model is still loading; open the session again");
    request_body(s, v.body_path);
  }
  s.params = v.body;
  s.preset.clear();
  sync_euler_from_params(s);
  s.pose_dirty = true;
  if (!v.code.empty()) {
    s.outfit.code = v.code;
    s.outfit.training_index = -1;
    ++s.outfit.code_version;
    // The session's model, when it is a model file (an untrained test network is a config JSON).
    if (v.model_source.rfind("untrained:", 0) != 0 && fs::exists(v.model_source) && v.model_source != s.outfit.model_path)
      s.outfit.model_path = v.model_source;
  }
  if (!v.fitted_points.empty()) {
    s.outfit.points = v.fitted_points;  // shown until the first re-drape arrives
    ++s.outfit.points_version;
  }
  s.session = std::move(v);
  s.session.error.clear();
  s.overlays = std::move(ov);
  // A video's session: the timeline over every frame (the session shows its reference frame).
  guarded(s, "Opening the video of the session", [&] { open_video_timeline(s, fs_.video); });
  s.view.image_view = true;
  s.view.show_outfit = true;
  s.steps[Step::Input] = StepState::Done;
  s.current_step = Step::Input;
  log_info("fit session ", dir, ": ", s.overlays.image_width, "x", s.overlays.image_height, " image, ",
           s.overlays.keypoints_px.size() / 3, " keypoints, ", s.session.fitted_points.size() / 3, " outfit points");
}

}  // namespace pd::ui
