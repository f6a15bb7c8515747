// The video session's timeline (see video_timeline.h).
#include "ui/video_timeline.h"

#include <algorithm>

#include "core/io/mask.h"
#include "core/util/error.h"
#include "core/util/log.h"
#include "ui/app_state.h"

namespace pd::ui {

namespace {
constexpr double kVideoPlaybackFps = 15.0;  // the outfit re-drapes at about this rate (docs/BENCHMARKS.md)
}

void open_video_timeline(AppState& s, const nlohmann::json& video) {
  s.video = VideoTimeline{};
  if (video.is_null()) return;
  VideoTimeline t;
  auto fit = std::make_shared<VideoFit>(video_fit_from_json(video, s.session.dir + "/video.json"));
  t.frames = std::make_shared<FrameSequence>(fit->video);  // pd::Error when the video is gone
  t.fit = fit;
  t.clock.set_length(int(fit->frames.size()), kVideoPlaybackFps);
  t.clock.set_loop(true);
  if (!fit->masks.empty()) {
    try {
      t.masks = numbered_images(fit->masks);
    } catch (const std::exception& e) {
      log_warning("video masks not shown: ", e.what());
    }
  }
  t.shown = std::max(0, fit->reference);
  t.clock.seek(t.shown);
  s.video = std::move(t);
}

void show_video_frame(AppState& s, int index) {
  VideoTimeline& t = s.video;
  if (!t.fit || t.fit->frames.empty()) return;
  index = std::clamp(index, 0, int(t.fit->frames.size()) - 1);
  const VideoFrameFit& f = t.fit->frames[size_t(index)];
  if (!t.frames) t.frames = std::make_shared<FrameSequence>(t.fit->video);
  const ImageU8 image = t.frames->read(f.position);
  if (image.width != t.fit->image_width || image.height != t.fit->image_height)
    throw_error(t.fit->video, f.name + " is " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                                  ", the fit had " + std::to_string(t.fit->image_width) + "x" +
                                  std::to_string(t.fit->image_height));
  Mask mask;
  const auto m = t.masks.find(f.number);
  if (m != t.masks.end()) {
    try {
      MaskOptions mo;
      mo.allow_empty = true;
      mask = load_cloth_mask(m->second, mo, image.width, image.height);
    } catch (const std::exception& e) {
      log_warning("mask of ", f.name, " not shown: ", e.what());
    }
  }
  // A skipped frame keeps the last camera and pose; it shows its image and why it was skipped.
  set_overlay_frame(s.overlays, image, mask.data.empty() ? nullptr : &mask, f.fitted ? f.keypoints : PersonKeypoints{},
                    f.fitted ? f.camera_original : s.overlays.camera);
  if (f.fitted) {
    s.params.pose = f.body.pose;
    s.params.betas = f.body.betas;
    s.params.trans = f.body.trans;
    s.preset.clear();
    sync_euler_from_params(s);
    s.pose_dirty = true;
    t.message = f.name + (f.mask_propagated ? " (mask propagated)" : "") + (f.reacquired ? " (re-acquired)" : "") +
                ": keypoint error " + std::to_string(f.reproj_px).substr(0, 4) + " px";
  } else {
    t.message = f.name + ": skipped: " + f.skipped;
  }
  t.shown = index;
  if (t.clock.frame() != index) t.clock.seek(index);  // the clock shows what is shown (a direct call)
}

void update_video_timeline(AppState& s) {
  VideoTimeline& t = s.video;
  const auto now = std::chrono::steady_clock::now();
  const double dt = t.ticking ? std::chrono::duration<double>(now - t.last_tick).count() : 0.0;
  t.last_tick = now;
  t.ticking = t.clock.playing();
  if (!t.fit || t.fit->frames.empty()) return;
  t.clock.advance(std::min(dt, 0.25));
  if (t.clock.frame() != t.shown) show_video_frame(s, t.clock.frame());
}

bool video_playing(const AppState& s) { return s.video.fit && s.video.clock.playing(); }

}  // namespace pd::ui
