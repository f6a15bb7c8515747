// A video session (`pointdrape fit-video`, video.json) in the real GUI loop: the Session panel's
// timeline shows each frame with its image, mask, keypoints and fitted body; a skipped frame shows
// its image and why; playing moves through the frames; a video fitted from the Input step opens
// its session with the timeline.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <thread>

#include "core/eval/eval_video.h"
#include "core/eval/make_capture.h"
#include "core/fit/fit_session.h"
#include "core/fit/video_fit.h"
#include "core/io/keypoints.h"
#include "core/util/files.h"
#include "tests/core/eval/capture_test_data.h"
#include "tests/ui/gui_test_util.h"
#include "ui/app_state.h"
#include "ui/gui_app.h"
#include "ui/video_timeline.h"
#include "ui/viewport.h"

namespace fs = std::filesystem;
using namespace pd::ui;
using pd::ui::testing::have_display;
using pd::ui::testing::window_options;

namespace {

constexpr int kW = 240, kH = 320;

pd::ImageU8 frame_image(int i) {  // a flat colour per frame: red grows with the frame
  pd::ImageU8 img{kW, kH, 3, std::vector<uint8_t>(size_t(kW) * kH * 3)};
  for (size_t p = 0; p < size_t(kW) * kH; ++p) {
    img.data[p * 3] = uint8_t(40 + 80 * i);
    img.data[p * 3 + 1] = 60;
    img.data[p * 3 + 2] = 180;
  }
  return img;
}

struct VideoSession {
  pd::ui::testing::TempDir tmp;
  fs::path dir = tmp.dir / "session";
  pd::VideoFit video;
  explicit VideoSession(const std::string& name) : tmp(name) {
    for (const char* sub : {"frames", "masks", "keypoints"}) fs::create_directories(tmp.dir / sub);
    const pd::CropTransform crop{512.0 / kH, (512.0 - 512.0 * kW / kH) / 2, 0.0, 512};
    video.video = (tmp.dir / "frames").string();
    video.masks = (tmp.dir / "masks").string();
    video.keypoints = (tmp.dir / "keypoints").string();
    video.image_width = kW;
    video.image_height = kH;
    video.crop_size = 512;
    video.betas[0] = 0.4f;
    video.code = {0.2f, -0.3f, 0.1f, 0.4f, 0.0f, -0.1f, 0.2f, 0.05f};
    for (int i = 0; i < 3; ++i) {
      char name[32];
      std::snprintf(name, sizeof name, "%06d.png", i);
      pd::save_image((tmp.dir / "frames" / name).string(), frame_image(i));
      pd::VideoFrameFit f;
      f.position = i;
      f.number = i;
      f.name = name;
      if (i == 1) {
        f.skipped = "no keypoint file for frame number 1";
        video.frames.push_back(f);
        continue;
      }
      pd::Mask m{kW, kH, std::vector<uint8_t>(size_t(kW) * kH, 0)};
      for (int y = 100 + 20 * i; y < 200 + 20 * i; ++y)
        for (int x = 80; x < 160; ++x) m.at(x, y) = 1;
      std::snprintf(name, sizeof name, "%06d_cloth.png", i);
      pd::save_mask((tmp.dir / "masks" / name).string(), m);
      f.fitted = true;
      f.crop = crop;
      f.camera_original = pd::Camera::front_view(kW, kH, 5000.0, 22.0 + i);
      f.camera = f.camera_original.transformed(crop.scale, crop.dx, crop.dy, 512, 512);
      f.body.betas = video.betas;
      f.body.pose[3 * 16 + 2] = -0.6f * float(i);  // the left shoulder lowers from frame to frame
      for (int k = 0; k < 6; ++k) f.keypoints.points[size_t(k)] = {60.0f + 20 * k, 50.0f + 30 * k + 5 * i, 0.9f};
      f.reproj_px = 1.5 + i;
      video.frames.push_back(f);
    }
    video.reference = 0;
    video.code_frames = {0, 2};
    // The session of the reference frame (frame 0), as fit-video writes it.
    pd::FitSession s;
    const pd::VideoFrameFit& f0 = video.frames[0];
    s.inputs.image = (tmp.dir / "frames" / "000000.png").string();
    s.inputs.mask = (tmp.dir / "masks" / "000000_cloth.png").string();
    s.inputs.mask_options.format = pd::MaskFormat::Binary;
    s.image_width = kW;
    s.image_height = kH;
    s.crop = crop;
    s.camera_original = f0.camera_original;
    s.camera = f0.camera;
    for (int k = 0; k < 6; ++k) {
      const auto c = crop.to_crop(f0.keypoints.points[size_t(k)].x, f0.keypoints.points[size_t(k)].y);
      s.keypoints_crop.points[size_t(k)] = {float(c[0]), float(c[1]), 0.9f};
    }
    s.body_path = pd::asset_path("body/default.npz");
    s.body = f0.body;
    s.code = video.code;
    s.video = pd::video_fit_to_json(video);
    pd::save_session(dir.string(), s);
  }
};

// Mean red of the photo overlay.
double overlay_red(const AppState& s) {
  const auto& px = s.overlays.image_rgba;
  double sum = 0;
  for (size_t i = 0; i < px.size(); i += 4) sum += px[i];
  return px.empty() ? -1 : sum / double(px.size() / 4);
}

}  // namespace

TEST(GuiVideo, TheTimelineShowsEachFramesImageMaskKeypointsAndBody) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY (run under xvfb-run)";
  VideoSession vs("pd_gui_video");
  GuiOptions opt = window_options(40, 1100, 720);
  opt.session_dir = vs.dir.string();
  opt.screenshot_path = pd::ui::testing::screenshot_path("video_timeline.png");
  opt.configure = [](AppState& s) { s.outfit.allow_other_body = true; };
  bool opened = false, frame2 = false, skipped = false, played = false;
  int first_played = -1;
  opt.on_frame = [&](AppState& s, int i) {
    if (i == 0) {
      ASSERT_TRUE(s.modal_message.empty()) << s.modal_message;
      ASSERT_TRUE(s.video.fit);
      EXPECT_EQ(s.video.fit->frames.size(), 3u);
      EXPECT_EQ(s.video.shown, 0);
      EXPECT_NEAR(overlay_red(s), 40, 1);
      opened = true;
      show_video_frame(s, 2);
      frame2 = true;
      EXPECT_NEAR(overlay_red(s), 200, 1);
      EXPECT_FLOAT_EQ(s.params.pose[3 * 16 + 2], -1.2f);
      EXPECT_FLOAT_EQ(s.params.betas[0], 0.4f);
      EXPECT_NEAR(s.overlays.camera.t[2], 24.0, 1e-9);  // frame 2's camera
      ASSERT_EQ(s.overlays.keypoints_px.size(), 6u * 3);
      EXPECT_FLOAT_EQ(s.overlays.keypoints_px[1], 60.0f);  // frame 2's keypoint 0, y = 50 + 10
      // The mask of frame 2 (rows 140..239) is tinted where it is, not where frame 0's was.
      const auto& m = s.overlays.mask_rgba;
      ASSERT_EQ(m.size(), size_t(kW) * kH * 4);
      EXPECT_EQ(m[(size_t(230) * kW + 100) * 4 + 3], 255);
      EXPECT_EQ(m[(size_t(110) * kW + 100) * 4 + 3], 0);
    } else if (i == 5) {
      show_video_frame(s, 1);  // skipped: its image, the last body kept, the reason shown
      EXPECT_NEAR(overlay_red(s), 120, 1);
      EXPECT_FLOAT_EQ(s.params.pose[3 * 16 + 2], -1.2f);
      EXPECT_NE(s.video.message.find("skipped: no keypoint file"), std::string::npos) << s.video.message;
      EXPECT_TRUE(s.overlays.keypoints_px.empty());
      skipped = true;
      s.video.clock.seek(0);
      s.video.clock.play();
      first_played = s.video.clock.frame();
    } else if (i > 5 && !played && s.video.shown != first_played) {
      played = true;  // playing moved on to another frame by itself
      s.video.clock.pause();
      s.video.clock.seek(2);
    } else if (s.drape_worker.busy()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    } else if (!played) {
      std::this_thread::sleep_for(std::chrono::milliseconds(30));
    }
  };
  bool checked = false;
  opt.on_exit = [&](AppState& s, Viewport&) {
    checked = true;
    EXPECT_TRUE(s.modal_message.empty()) << s.modal_message;
    EXPECT_EQ(s.video.shown, 2);
  };
  const GuiResult r = run_gui(opt);
  EXPECT_TRUE(r.body_loaded);
  EXPECT_TRUE(checked);
  EXPECT_TRUE(opened && frame2 && skipped);
  EXPECT_TRUE(played) << "playing did not move to another frame";
}

TEST(GuiVideo, AVideoThatIsGoneIsAnErrorAndTheSessionStaysOpen) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY (run under xvfb-run)";
  VideoSession vs("pd_gui_video_gone");
  // The session's own frame stays readable; the video folder the timeline reads is moved away.
  fs::copy_file(vs.tmp.dir / "frames" / "000000.png", vs.tmp.dir / "photo.png");
  pd::FitSession s = pd::load_session(vs.dir.string());
  s.inputs.image = (vs.tmp.dir / "photo.png").string();
  pd::save_session(vs.dir.string(), s);
  fs::rename(vs.tmp.dir / "frames", vs.tmp.dir / "frames_moved");
  GuiOptions opt = window_options(4, 900, 640);
  opt.session_dir = vs.dir.string();
  opt.configure = [](AppState& st) { st.outfit.allow_other_body = true; };
  bool checked = false;
  opt.on_exit = [&](AppState& st, Viewport&) {
    checked = true;
    EXPECT_NE(st.modal_message.find("frames"), std::string::npos) << st.modal_message;
    EXPECT_EQ(st.session.dir, vs.dir.string());
  };
  const GuiResult r = run_gui(opt);
  EXPECT_TRUE(r.body_loaded);
  EXPECT_TRUE(checked);
}

TEST(GuiVideo, FittingAVideoFromTheInputStepOpensItsSessionWithTheTimeline) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY (run under xvfb-run)";
  pd::ui::testing::TempDir tmp("pd_gui_video_fit");
  const std::string dir = tmp.dir.string();
  // A six-frame turn laid out as a user's video (frames/, masks/, keypoints/).
  pd::make_capture(pd_test::small_capture(dir + "/capture", "skirt", 4, 6, 128, 1, pd_test::fast_garment_config(dir)));
  ASSERT_EQ(pd::write_capture_as_video(dir + "/capture", dir + "/video"), 6);
  const std::string out = dir + "/session";
  GuiOptions opt = window_options(30000 * pd::ui::testing::kFrameBudgetScale, 1200, 800);  // a ceiling: quits when fitted
  opt.configure = [&](AppState& s) {
    s.current_step = Step::Input;
    s.fit.video = dir + "/video/frames";
    s.fit.video_masks = dir + "/video/masks";
    s.fit.video_keypoints = dir + "/video/keypoints";
    s.fit.out_dir = out;
    s.fit.outfit_config = pd_test::fast_outfit_config(dir);
  };
  bool started = false, saw_progress = false;
  opt.on_frame = [&](AppState& s, int) {
    if (!started && s.body) {
      start_video_fit(s);
      started = true;
      return;
    }
    if (started && fit_running(s) && s.fit.job.progress().step > 0) saw_progress = true;
    if (started && !fit_running(s) && s.fit.reported) s.quit = true;
  };
  std::string modal, session_dir;
  size_t timeline_frames = 0;
  opt.on_exit = [&](AppState& s, Viewport&) {
    modal = s.modal_message;
    session_dir = s.session.dir;
    timeline_frames = s.video.fit ? s.video.fit->frames.size() : 0;
  };
  run_gui(opt);
  ASSERT_TRUE(started);
  EXPECT_TRUE(modal.empty()) << modal;
  EXPECT_TRUE(saw_progress);
  EXPECT_EQ(fs::path(session_dir).lexically_normal(), fs::path(out).lexically_normal());
  EXPECT_EQ(timeline_frames, 6u);
  EXPECT_TRUE(fs::exists(out + "/video.json"));
}
