// `pointdrape --session DIR` in the real GUI loop: a fit session written here with
// save_session (photo + mask PNGs through OpenCV) opens with its photo as backdrop
// through the session camera, the mask overlay, keypoints, the fitted body, and the
// outfit re-draped live from the session's code when the pose changes.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <thread>

#include "core/fit/fit_session.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "render/scene.h"
#include "tests/ui/gui_test_util.h"
#include "ui/app_state.h"
#include "ui/gui_app.h"
#include "ui/viewport.h"

namespace fs = std::filesystem;
using namespace pd::ui;
using pd::ui::testing::have_display;
using pd::ui::testing::max_abs_diff;
using pd::ui::testing::window_options;

namespace {

constexpr int kW = 320, kH = 480;

struct TinySession {
  pd::ui::testing::TempDir tmp;
  fs::path dir = tmp.dir / "session";  // the session folder (saving swaps it whole)
  fs::path inputs = tmp.dir / "inputs";  // the photo and mask it was fitted to
  pd::FitSession session;
  explicit TinySession(const std::string& name) : tmp(name) {
    fs::create_directories(inputs);
    // Photo: blue with a lighter box where the torso is; mask: that box.
    pd::ImageU8 img{kW, kH, 3, std::vector<uint8_t>(size_t(kW) * kH * 3)};
    pd::Mask mask{kW, kH, std::vector<uint8_t>(size_t(kW) * kH, 0)};
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) {
        const bool box = x > 110 && x < 210 && y > 140 && y < 300;
        const uint8_t c[3] = {uint8_t(box ? 120 : 30), uint8_t(box ? 140 : 60), uint8_t(box ? 230 : 200)};
        for (int k = 0; k < 3; ++k) img.at(x, y, k) = c[k];
        mask.at(x, y) = box;
      }
    pd::save_image((inputs / "photo.png").string(), img);
    pd::save_mask((inputs / "mask.png").string(), mask);
    pd::FitSession& s = session;
    s.inputs.image = (inputs / "photo.png").string();
    s.inputs.mask = (inputs / "mask.png").string();
    s.inputs.mask_options.format = pd::MaskFormat::Binary;
    s.image_width = kW;
    s.image_height = kH;
    s.crop = pd::CropTransform{512.0 / kH, (512.0 - 512.0 * kW / kH) / 2, 0.0, 512};
    s.camera_original = pd::Camera::front_view(kW, kH, 5000.0, 22.0);
    s.camera = s.camera_original.transformed(s.crop.scale, s.crop.dx, s.crop.dy, 512, 512);
    // Keypoints (crop pixels): the projections of a few body-height points.
    for (int k = 0; k < 6; ++k) {
      const auto uv = s.camera.project({0.1 * (k - 2.5), 0.5 - 0.25 * k, 0.0});
      s.keypoints_crop.points[k] = {float(uv[0]), float(uv[1]), 0.9f};
    }
    s.body_path = pd::asset_path("body/default.npz");
    s.body.betas[0] = 0.5f;
    s.code = {0.2f, -0.3f, 0.1f, 0.4f, 0.0f, -0.1f, 0.2f, 0.05f};
    s.points.assign(8192 * 3, 0.0f);  // a stand-in cloud: the GUI must replace it by a re-drape
    for (int i = 0; i < 8192; ++i) s.points[i * 3 + 1] = 0.001f * (i % 500);
    s.model_source = "";
    s.mask_iou = 0.81;
    s.reproj_px = 2.5;
    pd::save_session(dir.string(), s);
  }
};


}  // namespace

TEST(GuiSession, OpensThePhotoMaskKeypointsAndRetargetsLive) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY (run under xvfb-run)";
  TinySession ts("pd_gui_session");
  GuiOptions opt = window_options(60, 1000, 700);
  opt.session_dir = ts.dir.string();
  opt.screenshot_path = pd::ui::testing::screenshot_path("gui_session.png");
  opt.configure = [](AppState& s) { s.outfit.allow_other_body = true; };
  std::vector<float> fitted_pose_points;
  pd::render::RgbaImage shot;
  opt.on_frame = [&](AppState& s, int i) {
    if (i == 0) {
      fitted_pose_points = s.outfit.points;
      set_joint_euler(s, 17, {0.0f, 0.0f, 50.0f});  // right shoulder down: retarget
    } else if (s.drape_worker.busy()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  };
  opt.on_screenshot = [&](const pd::render::RgbaImage& img) { shot = img; };
  bool checked = false;
  opt.on_exit = [&](AppState& s, Viewport& v) {
    checked = true;
    ASSERT_TRUE(s.modal_message.empty()) << s.modal_message;
    EXPECT_EQ(s.session.dir, ts.dir.string());
    EXPECT_FLOAT_EQ(s.params.betas[0], 0.5f);
    EXPECT_EQ(s.outfit.code, ts.session.code);
    EXPECT_TRUE(Viewport::image_view(s));
    const pd::render::Scene& sc = v.scene();
    EXPECT_FALSE(sc.backdrop.empty());
    EXPECT_TRUE(sc.backdrop.visible);
    EXPECT_EQ(sc.backdrop.camera.width, kW);
    EXPECT_NEAR(sc.backdrop.camera.fx, 5000.0f, 1e-3f);
    EXPECT_FALSE(sc.mask.empty());
    EXPECT_TRUE(sc.mask.visible);
    // Keypoints lie on their camera rays: they project back onto their original-image pixels.
    ASSERT_EQ(s.overlays.keypoints_world.size(), 6u * 3);
    for (int k = 0; k < 6; ++k) {
      const glm::vec2 uv = pd::render::project(
          sc.backdrop.camera, {s.overlays.keypoints_world[k * 3], s.overlays.keypoints_world[k * 3 + 1], s.overlays.keypoints_world[k * 3 + 2]});
      const auto orig = ts.session.crop.to_original(ts.session.keypoints_crop.points[k].x, ts.session.keypoints_crop.points[k].y);
      EXPECT_NEAR(uv.x, orig[0], 0.05) << k;
      EXPECT_NEAR(uv.y, orig[1], 0.05) << k;
    }
    // The outfit was re-draped from the code (not the stand-in cloud) and followed the new pose.
    ASSERT_EQ(fitted_pose_points.size(), 8192u * 3);
    EXPECT_GT(max_abs_diff(fitted_pose_points, ts.session.points), 0.05);
    EXPECT_FALSE(s.drape_worker.busy());
    EXPECT_GT(max_abs_diff(fitted_pose_points, s.outfit.points), 0.02) << "the outfit did not follow the pose";
    const auto d = s.drape_worker.draper();
    ASSERT_TRUE(d);
    EXPECT_LT(max_abs_diff(d->drape(ts.session.code, s.drape_points, {0, 0, 0}), s.outfit.points), 1e-4);
    EXPECT_EQ(sc.outfit.size(), 8192u);
  };
  const GuiResult r = run_gui(opt);
  ASSERT_TRUE(checked);
  EXPECT_TRUE(r.body_loaded);
  // The photo fills the image view: its blue covers a good part of the viewport (x 220..620).
  long blue = 0, green = 0, n = 0;
  for (int y = 40; y < 640; ++y)
    for (int x = 230; x < 610; ++x, ++n) {
      const uint8_t* p = shot.at(x, y);
      blue += std::abs(p[0] - 30) < 12 && std::abs(p[1] - 60) < 12 && std::abs(p[2] - 200) < 12;
      green += p[1] > p[0] + 30 && p[1] > p[2];  // the mask overlay tints the box green
    }
  EXPECT_GT(double(blue) / n, 0.2) << "the photo is not drawn";
  EXPECT_GT(green, 500) << "the mask overlay is not drawn";
}

TEST(GuiSession, ABadFolderIsAnErrorDialogAndTheAppStaysOpen) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY (run under xvfb-run)";
  const std::string bad = (fs::temp_directory_path() / "pd_no_such_session").string();
  GuiOptions opt = window_options(4, 900, 640);
  opt.session_dir = bad;
  bool checked = false;
  opt.on_exit = [&](AppState& s, Viewport&) {
    checked = true;
    EXPECT_NE(s.modal_message.find(bad), std::string::npos) << s.modal_message;
    EXPECT_TRUE(s.session.dir.empty());
  };
  const GuiResult r = run_gui(opt);
  EXPECT_TRUE(checked);
  EXPECT_TRUE(r.body_loaded);
  EXPECT_EQ(r.frame_ms.size(), 4u);
}

TEST(GuiSession, AMalformedSessionNamesTheFileAndKeepsTheState) {
  TinySession ts("pd_gui_session_bad");
  AppState s;
  s.params.betas[2] = 1.25f;
  std::ofstream(ts.dir / "session.json") << R"({"format": "pointdrape-fit-session", "version": 1})";
  try {
    open_session(s, ts.dir.string());
    FAIL() << "expected pd::Error";
  } catch (const pd::Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("session.json"), std::string::npos) << m;
    EXPECT_NE(m.find("inputs"), std::string::npos) << m;
  }
  EXPECT_TRUE(s.session.dir.empty());
  EXPECT_FLOAT_EQ(s.params.betas[2], 1.25f);
  // The photo missing: the error names it.
  TinySession ts2("pd_gui_session_nophoto");
  fs::remove(ts2.inputs / "photo.png");
  try {
    open_session(s, ts2.dir.string());
    FAIL() << "expected pd::Error";
  } catch (const pd::Error& e) {
    EXPECT_NE(std::string(e.what()).find("photo.png"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(s.session.dir.empty());
}
